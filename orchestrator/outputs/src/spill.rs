//! Spill files: fixed-width records of little-endian `f64`, written while a run or a merge
//! streams and read back in passes, so what would otherwise be held in memory (a run's samples
//! for its metrics, a sweep's metric values for its percentiles) stays on disk.

use std::io::{self, Read};

/// Calls `f` with each record of `width` values in `reader`, in order, until the end.
pub fn each_record(reader: impl Read, width: usize, mut f: impl FnMut(&[f64])) -> io::Result<()> {
    let mut reader = io::BufReader::with_capacity(1 << 16, reader);
    let mut bytes = vec![0u8; 8 * width];
    let mut record = vec![0.0; width];
    loop {
        match reader.read_exact(&mut bytes) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e),
        }
        for (x, b) in record.iter_mut().zip(bytes.chunks_exact(8)) {
            *x = f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]);
        }
        f(&record);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn records_come_back_in_order_and_a_partial_tail_is_ignored() {
        let mut bytes: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        bytes.extend_from_slice(&[0u8; 5]);
        let mut seen = Vec::new();
        super::each_record(&bytes[..], 2, |r| seen.push(r.to_vec())).unwrap_or_else(|e| {
            panic!("{e}");
        });
        assert_eq!(seen, vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
    }
}
