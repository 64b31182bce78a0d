//! The trajectory CSV the examples write: columns time, every input (the values held during the
//! step that ends at that time), every output; each number in Rust's shortest round-trip
//! exponent form, so other tools read back the exact `f64`.

use std::io::Write;

use mujoco_plant::Plant;

/// Writes the header on creation, then one row per [`TrajectoryCsv::row`].
pub struct TrajectoryCsv {
    file: std::io::BufWriter<std::fs::File>,
}

impl TrajectoryCsv {
    /// Creates `path` with the header for `plant`.
    pub fn create(path: &str, plant: &Plant) -> std::io::Result<Self> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let header: Vec<&str> = std::iter::once("time")
            .chain(plant.inputs().iter().map(|s| s.name.as_str()))
            .chain(plant.outputs().iter().map(|s| s.name.as_str()))
            .collect();
        writeln!(file, "{}", header.join(","))?;
        Ok(Self { file })
    }

    /// The plant's current time and outputs, with the inputs `u` that led there.
    pub fn row(&mut self, plant: &Plant, u: &[f64]) -> std::io::Result<()> {
        let cells: Vec<String> = std::iter::once(plant.time())
            .chain(u.iter().copied())
            .chain(plant.output_values().iter().copied())
            .map(|v| format!("{v:e}"))
            .collect();
        writeln!(self.file, "{}", cells.join(","))
    }
}
