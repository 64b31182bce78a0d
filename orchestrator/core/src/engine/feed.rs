//! How an input gets its value from the bus: one slot, or the sum of several connections (each
//! with SSP's linear transformation) and additive disturbances.

use control_math::waveform::Waveform;

use crate::system::model::Linear;

/// How an input gets its value.
#[derive(Debug)]
pub(crate) enum Feed {
    Direct(usize),
    /// Held at a value by [`crate::session::Session::override_input`], written to the
    /// column if the input has one.
    Held {
        value: f64,
        column: Option<usize>,
    },
    /// `0.0 + Σ terms`, then `+ Σ disturbances`, written to the column if it has one.
    Sum {
        terms: Vec<(usize, Option<Linear>)>,
        disturbances: Vec<Waveform>,
        column: Option<usize>,
    },
}

impl Feed {
    #[inline]
    pub(crate) fn value(&self, bus: &mut [f64], t: f64) -> f64 {
        match self {
            Feed::Direct(slot) => bus[*slot],
            Feed::Held { value, column } => {
                if let Some(c) = column {
                    bus[*c] = *value;
                }
                *value
            }
            Feed::Sum {
                terms,
                disturbances,
                column,
            } => {
                let mut u = terms.iter().fold(0.0, |acc, &(s, tr)| {
                    acc + match tr {
                        None => bus[s],
                        Some(l) => l.factor * bus[s] + l.offset,
                    }
                });
                u += disturbances.iter().map(|d| d.value(t)).sum::<f64>();
                if let Some(c) = column {
                    bus[*c] = u;
                }
                u
            }
        }
    }
}

impl Feed {
    /// The bus column that shows the value applied, if the input has one.
    pub(crate) fn column(&self) -> Option<usize> {
        match self {
            Feed::Direct(_) => None,
            Feed::Held { column, .. } | Feed::Sum { column, .. } => *column,
        }
    }
}
