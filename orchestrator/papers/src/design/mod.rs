//! Recomputation of the papers' frequency-domain and tuning figures: each printed number next to
//! ours, whether they agree by the one rule of [`judge`], and — where they do not — what
//! recomputation established as the reason. `cosim reproduce --design` renders these rows as
//! `docs/reproduction.md`.

pub mod judge;
pub mod p000;
pub mod p001;
pub mod p002;
pub mod p003;

pub use judge::{Exception, Outcome, Printed, Status, Verdict};
use serde::Serialize;

/// Why a paper's rows could not be computed. A failed computation is an error, never a row
/// that says *mismatch*.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// A control-math computation failed.
    #[error(transparent)]
    Math(#[from] control_math::error::Error),
    /// A printed literal in a paper's module does not parse.
    #[error(transparent)]
    Literal(#[from] judge::LiteralError),
}

/// Result of the design rows.
pub type Result<T> = std::result::Result<T, DesignError>;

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
    /// Agreement, from the comparison of `printed` with `ours` (or cited / not printed).
    pub status: Status,
    /// How it was recomputed and, for mismatches, why they differ; ends with what the
    /// comparison found (the bound that excluded ours, a condition's residual).
    pub note: String,
}

impl Row {
    /// A printed value compared with ours: the status is the verdict's.
    pub(crate) fn judged(
        paper: &'static str,
        item: &str,
        printed: &str,
        ours: String,
        verdict: &Verdict,
        note: &str,
    ) -> Row {
        let mut note = note.to_owned();
        for r in verdict.remarks() {
            if !note.is_empty() {
                note.push(' ');
            }
            note.push_str(r);
        }
        Row {
            paper,
            item: item.into(),
            printed: printed.into(),
            ours,
            status: Status::from(verdict),
            note,
        }
    }

    /// A value the paper cites from its own measurements: nothing recomputed.
    pub(crate) fn cited(paper: &'static str, item: &str, printed: &str, note: &str) -> Row {
        Row {
            paper,
            item: item.into(),
            printed: printed.into(),
            ours: "cited".into(),
            status: Status::cited(),
            note: note.into(),
        }
    }

    /// A value the paper does not print: ours, for reference. `context` says what the paper
    /// prints nearby, or "—".
    pub(crate) fn not_printed(
        paper: &'static str,
        item: &str,
        context: &str,
        ours: String,
        note: &str,
    ) -> Row {
        Row {
            paper,
            item: item.into(),
            printed: context.into(),
            ours,
            status: Status::not_printed(),
            note: note.into(),
        }
    }
}

/// Up to 10 significant digits, without float noise (`99.99999999999999` prints as `100`).
pub(crate) fn num(x: f64) -> String {
    let s = format!("{:.10e}", x);
    let v: f64 = s.parse().unwrap_or(x);
    format!("{v}")
}

/// The printed literals of a row, parsed.
pub(crate) fn printed(lits: &[&'static str]) -> Result<Vec<Printed>> {
    Ok(lits
        .iter()
        .map(|&l| Printed::new(l))
        .collect::<std::result::Result<_, _>>()?)
}

/// All rows, paper by paper.
pub fn all_rows() -> Result<Vec<Row>> {
    let mut r = p000::rows()?;
    r.extend(p001::rows()?);
    r.extend(p002::rows()?);
    r.extend(p003::rows()?);
    Ok(r)
}
