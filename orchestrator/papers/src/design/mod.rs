//! Recomputation of the papers' frequency-domain and tuning figures: each printed number next to
//! ours, whether they agree, and — where they do not — what recomputation established as the
//! reason. `cosim reproduce --design` renders these rows as `docs/reproduction.md`.

pub mod p000;
pub mod p001;
pub mod p002;
pub mod p003;

use control_math::error::Result;
use serde::Serialize;

/// Agreement of one printed figure with the recomputed one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Status {
    /// Agrees to the printed precision.
    Match,
    /// Disagrees; the note gives the reason found by recomputation.
    Mismatch,
    /// Cited, not recomputable from the paper (e.g. plant identification from measurements).
    Cited,
    /// Not printed in the paper; our value for reference.
    NotPrinted,
}

/// One figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Paper number (000–003).
    pub paper: &'static str,
    /// Equation / table / figure and quantity.
    pub item: String,
    /// Value as printed.
    pub printed: String,
    /// Recomputed value.
    pub ours: String,
    /// Agreement.
    pub status: Status,
    /// How it was recomputed and, for mismatches, why they differ.
    pub note: String,
}

pub(crate) fn row(
    paper: &'static str,
    item: &str,
    printed: &str,
    ours: String,
    status: Status,
    note: &str,
) -> Row {
    Row {
        paper,
        item: item.into(),
        printed: printed.into(),
        ours,
        status,
        note: note.into(),
    }
}

/// True if `ours` rounds to `printed` at the printed number of decimals (`decimals`), with a
/// half-unit tolerance.
pub(crate) fn rounds_to(ours: f64, printed: f64, decimals: i32) -> bool {
    (ours - printed).abs() <= 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9)
}

/// Up to 10 significant digits, without float noise (`99.99999999999999` prints as `100`).
pub(crate) fn num(x: f64) -> String {
    let s = format!("{:.10e}", x);
    let v: f64 = s.parse().unwrap_or(x);
    format!("{v}")
}

pub(crate) fn st(ok: bool) -> Status {
    if ok { Status::Match } else { Status::Mismatch }
}

/// All rows, paper by paper.
pub fn all_rows() -> Result<Vec<Row>> {
    let mut r = p000::rows()?;
    r.extend(p001::rows()?);
    r.extend(p002::rows()?);
    r.extend(p003::rows()?);
    Ok(r)
}
