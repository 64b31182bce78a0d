//! The signals as a ROS 2 `sensor_msgs/msg/JointState` in CDR (MCAP's `ros2msg` schema and
//! `cdr` message encodings): one message per communication point, `name` the signals' names,
//! `position` their values, `velocity` and `effort` empty, the stamp the simulation time.
//!
//! Why a ROS 2 message beside the protobuf `/signals`: `JointState` is one of the messages
//! Rerun's MCAP reader turns into `Scalars` by itself (one named series per signal, no lens to
//! write), PlotJuggler's ROS 2 parser shows it as one series per name, and ROS 2's own tools
//! (`ros2 bag`, rosbag2's MCAP storage) read `ros2msg`/`cdr` channels. The protobuf message
//! keeps what a JointState cannot: a named field per signal for Foxglove's message paths, and
//! the unit in the schema.
//!
//! Everything of a message but the stamp and the values is the same at every point, so it is
//! laid out once ([`JointStates::new`]) and a message is three copies.

/// `sensor_msgs/msg/JointState` with its dependencies, in the concatenated `.msg` form MCAP's
/// `ros2msg` schema encoding specifies (each dependency after a line of `=` and `MSG: name`).
pub const SCHEMA: &str = "\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

/// The schema's name, as ROS 2 tools spell types.
pub const SCHEMA_NAME: &str = "sensor_msgs/msg/JointState";

/// The CDR encapsulation header: plain CDR, little-endian, no options.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A CDR writer's buffer; offsets (and so alignment) count from after the encapsulation header.
struct Cdr(Vec<u8>);

impl Cdr {
    fn offset(&self) -> usize {
        self.0.len() - ENCAPSULATION.len()
    }

    fn align(&mut self, n: usize) {
        while !self.offset().is_multiple_of(n) {
            self.0.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// A CDR string: its length with the terminating NUL, its bytes, the NUL.
    fn string(&mut self, s: &str) {
        self.u32(u32::try_from(s.len() + 1).unwrap_or(u32::MAX));
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
}

/// The messages of a run's signals: the constant parts, laid out once.
#[derive(Debug, Clone)]
pub struct JointStates {
    /// From the end of the stamp through `position`'s length and its alignment to 8.
    middle: Vec<u8>,
    count: usize,
}

/// After the values: `velocity` and `effort`, both empty. Sixteen zero bytes read as two empty
/// sequences whether a decoder aligns an empty `float64[]` to 8 (Fast-CDR does) or not.
const EMPTY_TAIL: [u8; 16] = [0; 16];

impl JointStates {
    /// The messages of signals with these names, in this order.
    pub fn new<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> Self {
        let count = names.len();
        // Header: the stamp (8 bytes, written per message), then the empty frame_id.
        let mut cdr = Cdr(ENCAPSULATION.to_vec());
        cdr.0.extend_from_slice(&[0; 8]);
        cdr.string("");
        cdr.u32(u32::try_from(count).unwrap_or(u32::MAX));
        for name in names {
            cdr.string(name);
        }
        cdr.u32(u32::try_from(count).unwrap_or(u32::MAX));
        cdr.align(8);
        let middle = cdr.0.split_off(ENCAPSULATION.len() + 8);
        Self { middle, count }
    }

    /// Appends the message of time `ns` (nanoseconds) and these values (as many as names).
    pub fn encode(&self, ns: u64, values: impl Iterator<Item = f64>, out: &mut Vec<u8>) {
        out.extend_from_slice(&ENCAPSULATION);
        let sec = i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX);
        out.extend_from_slice(&sec.to_le_bytes());
        out.extend_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
        out.extend_from_slice(&self.middle);
        let start = out.len();
        for v in values.take(self.count) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        debug_assert_eq!(out.len() - start, 8 * self.count);
        out.extend_from_slice(&EMPTY_TAIL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A CDR reader written from the OMG spec for this one message, as a check of the layout
    /// (the Python tests decode the file with mcap-ros2-support and Rerun).
    struct Reader<'a>(&'a [u8], usize);

    impl Reader<'_> {
        fn align(&mut self, n: usize) {
            while !(self.1 - 4).is_multiple_of(n) {
                self.1 += 1;
            }
        }
        fn u32(&mut self) -> u32 {
            self.align(4);
            let v = u32::from_le_bytes(self.0[self.1..self.1 + 4].try_into().unwrap());
            self.1 += 4;
            v
        }
        fn string(&mut self) -> String {
            let n = self.u32() as usize;
            let s = std::str::from_utf8(&self.0[self.1..self.1 + n - 1]).unwrap();
            assert_eq!(self.0[self.1 + n - 1], 0);
            self.1 += n;
            s.into()
        }
        fn f64s(&mut self) -> Vec<f64> {
            let n = self.u32() as usize;
            if n > 0 {
                self.align(8);
            }
            (0..n)
                .map(|_| {
                    let v = f64::from_le_bytes(self.0[self.1..self.1 + 8].try_into().unwrap());
                    self.1 += 8;
                    v
                })
                .collect()
        }
    }

    #[test]
    fn a_message_decodes_to_its_stamp_names_and_values() {
        let names = ["plant.x", "pi_x.u", "a"];
        let states = JointStates::new(names.iter().copied());
        let mut out = Vec::new();
        states.encode(
            3_250_000_001,
            [0.5, f64::NAN, -1e-300].into_iter(),
            &mut out,
        );
        assert_eq!(out[..4], ENCAPSULATION);
        let mut r = Reader(&out, 4);
        assert_eq!((r.u32(), r.u32()), (3, 250_000_001));
        assert_eq!(r.string(), "");
        let n = r.u32() as usize;
        let got: Vec<String> = (0..n).map(|_| r.string()).collect();
        assert_eq!(got, names);
        let position = r.f64s();
        assert_eq!(position[0], 0.5);
        assert!(position[1].is_nan());
        assert_eq!(position[2], -1e-300);
        assert!(r.f64s().is_empty() && r.f64s().is_empty());
        assert!(r.1 <= out.len());
    }
}
