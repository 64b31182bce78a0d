//! Time functions for references and disturbances: constant, step, pulse, sine and ramp.
//!
//! One definition for every place that evaluates them: the orchestrator's scenarios (whose TOML
//! `signal = { kind = "step", time = 1, final = 0.27 }` tables deserialize into [`Waveform`]
//! through the serde attributes below) and controller-fmu's `waveform` FMU, which outputs
//! [`Waveform::value`] at each communication point, so a scenario's reference exported to another
//! master as that FMU is the same signal bit for bit.

use serde::Deserialize;

/// A time function: the shape of references and disturbances.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Waveform {
    /// `value` for all t.
    Constant { value: f64 },
    /// `initial` before `time`, `final` from `time` on.
    Step {
        time: f64,
        #[serde(default)]
        initial: f64,
        #[serde(rename = "final")]
        final_value: f64,
    },
    /// `amplitude` for `duration` seconds from `time` (an impulse of area amplitude·duration).
    Pulse {
        time: f64,
        duration: f64,
        amplitude: f64,
    },
    /// `offset + amplitude·sin(2π·frequency·(t − time) + phase)` from `time` on, `offset` before.
    Sine {
        #[serde(default)]
        time: f64,
        amplitude: f64,
        /// [Hz]
        frequency: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        offset: f64,
    },
    /// From 0 at `time`, rising at `slope` per second, held at `final` if given.
    Ramp {
        time: f64,
        slope: f64,
        #[serde(default, rename = "final")]
        final_value: Option<f64>,
    },
}

impl Waveform {
    /// Whether the waveform changes at [`start_time`](Self::start_time): a step that steps, a
    /// pulse, sine or ramp that is not zero. (A constant, or a step from 0 to 0, is no event.)
    pub fn changes(&self) -> bool {
        match *self {
            Waveform::Constant { .. } => false,
            Waveform::Step {
                initial,
                final_value,
                ..
            } => initial != final_value,
            Waveform::Pulse {
                amplitude,
                duration,
                ..
            } => amplitude != 0.0 && duration > 0.0,
            Waveform::Sine { amplitude, .. } => amplitude != 0.0,
            Waveform::Ramp { slope, .. } => slope != 0.0,
        }
    }

    /// The value at time `t`. Every jump is closed on the right: a step is `final` at
    /// `t == time`, a pulse is `amplitude` at `t == time` and 0 at `t == time + duration`.
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Waveform::Constant { value } => value,
            Waveform::Step {
                time,
                initial,
                final_value,
            } => {
                if t >= time {
                    final_value
                } else {
                    initial
                }
            }
            Waveform::Pulse {
                time,
                duration,
                amplitude,
            } => {
                if t >= time && t < time + duration {
                    amplitude
                } else {
                    0.0
                }
            }
            Waveform::Sine {
                time,
                amplitude,
                frequency,
                phase,
                offset,
            } => {
                if t >= time {
                    offset
                        + amplitude
                            * (2.0 * std::f64::consts::PI * frequency * (t - time) + phase).sin()
                } else {
                    offset
                }
            }
            Waveform::Ramp {
                time,
                slope,
                final_value,
            } => {
                let v = if t >= time { slope * (t - time) } else { 0.0 };
                match final_value {
                    Some(f) if (slope >= 0.0 && v > f) || (slope < 0.0 && v < f) => f,
                    _ => v,
                }
            }
        }
    }

    /// The value the waveform settles at (used as the target of step metrics); NaN for a ramp
    /// without `final`, which settles nowhere.
    pub fn final_value(&self) -> f64 {
        match *self {
            Waveform::Constant { value } => value,
            Waveform::Step { final_value, .. } => final_value,
            Waveform::Pulse { .. } => 0.0,
            Waveform::Sine { offset, .. } => offset,
            Waveform::Ramp { final_value, .. } => final_value.unwrap_or(f64::NAN),
        }
    }

    /// When the waveform starts changing (the start of a step response).
    pub fn start_time(&self) -> f64 {
        match *self {
            Waveform::Constant { .. } => 0.0,
            Waveform::Step { time, .. }
            | Waveform::Pulse { time, .. }
            | Waveform::Ramp { time, .. } => time,
            Waveform::Sine { time, .. } => time,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waveforms() {
        let s = Waveform::Step {
            time: 1.0,
            initial: 0.0,
            final_value: 2.0,
        };
        assert_eq!((s.value(0.999), s.value(1.0)), (0.0, 2.0));
        let p = Waveform::Pulse {
            time: 1.0,
            duration: 0.5,
            amplitude: 3.0,
        };
        assert_eq!((p.value(0.9), p.value(1.2), p.value(1.5)), (0.0, 3.0, 0.0));
        let r = Waveform::Ramp {
            time: 1.0,
            slope: 2.0,
            final_value: Some(1.0),
        };
        assert_eq!((r.value(1.25), r.value(5.0)), (0.5, 1.0));
        let down = Waveform::Ramp {
            time: 0.0,
            slope: -1.0,
            final_value: Some(-0.5),
        };
        assert_eq!((down.value(0.25), down.value(2.0)), (-0.25, -0.5));
        let sine = Waveform::Sine {
            time: 1.0,
            amplitude: 2.0,
            frequency: 0.25,
            phase: 0.0,
            offset: 1.0,
        };
        assert_eq!((sine.value(0.5), sine.value(1.0)), (1.0, 1.0));
        assert!((sine.value(2.0) - 3.0).abs() < 1e-15);
        assert_eq!(
            (s.final_value(), p.final_value(), sine.final_value()),
            (2.0, 0.0, 1.0)
        );
        assert!(
            Waveform::Ramp {
                time: 0.0,
                slope: 1.0,
                final_value: None
            }
            .final_value()
            .is_nan()
        );
        assert_eq!((s.start_time(), sine.start_time()), (1.0, 1.0));
    }

    /// The scenario spelling: `kind` tag, snake_case kinds, `final`, optional fields defaulted,
    /// unknown keys rejected. (No TOML or JSON parser in this crate: a map of serde values.)
    #[test]
    fn deserializes_from_the_scenario_spelling() {
        use serde::de::value::{Error, MapDeserializer};
        use serde::de::{IntoDeserializer, Visitor};

        /// A scalar of a scenario table: a string (the kind) or a number.
        enum V {
            S(&'static str),
            F(f64),
        }
        impl<'de> IntoDeserializer<'de, Error> for V {
            type Deserializer = Self;
            fn into_deserializer(self) -> Self {
                self
            }
        }
        impl<'de> serde::Deserializer<'de> for V {
            type Error = Error;
            fn deserialize_any<W: Visitor<'de>>(self, w: W) -> Result<W::Value, Error> {
                match self {
                    V::S(s) => w.visit_borrowed_str(s),
                    V::F(x) => w.visit_f64(x),
                }
            }
            serde::forward_to_deserialize_any! {
                bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
                byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map struct
                enum identifier ignored_any
            }
        }
        let de = |kind: &'static str, fields: &[(&'static str, f64)]| {
            let pairs = std::iter::once(("kind", V::S(kind)))
                .chain(fields.iter().map(|&(k, x)| (k, V::F(x))));
            Waveform::deserialize(MapDeserializer::<_, Error>::new(pairs))
        };
        assert_eq!(
            de("step", &[("time", 1.0), ("final", 0.27)]).unwrap(),
            Waveform::Step {
                time: 1.0,
                initial: 0.0,
                final_value: 0.27
            }
        );
        assert_eq!(
            de("sine", &[("amplitude", 2.0), ("frequency", 0.5)]).unwrap(),
            Waveform::Sine {
                time: 0.0,
                amplitude: 2.0,
                frequency: 0.5,
                phase: 0.0,
                offset: 0.0
            }
        );
        assert_eq!(
            de("ramp", &[("time", 0.0), ("slope", 1.0), ("final", 2.0)]).unwrap(),
            Waveform::Ramp {
                time: 0.0,
                slope: 1.0,
                final_value: Some(2.0)
            }
        );
        assert_eq!(
            de("ramp", &[("time", 0.0), ("slope", 1.0)]).unwrap(),
            Waveform::Ramp {
                time: 0.0,
                slope: 1.0,
                final_value: None
            }
        );
        assert_eq!(
            de("constant", &[("value", 3.0)]).unwrap(),
            Waveform::Constant { value: 3.0 }
        );
        let fields = [("time", 0.0), ("duration", 1.0), ("amplitude", 1.0)];
        assert!(de("pulse", &fields).is_ok());
        let typo = [fields.as_slice(), &[("amplitud", 1.0)]].concat();
        let e = de("pulse", &typo).unwrap_err().to_string();
        assert!(e.contains("amplitud"), "{e}");
        let e = de("square", &[]).unwrap_err().to_string();
        assert!(e.contains("square"), "{e}");
    }
}
