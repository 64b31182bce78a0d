//! # The tolerance rule
//!
//! The statement below is [`RULE`]; `cosim reproduce --design` renders it, and the exceptions
//! of [`Exception::ALL`] with their reasons, into the report's header.
//!
#![doc = include_str!("rule.md")]
//!
//! # Why verdicts live here
//!
//! A [`Status`] of *match* or *mismatch* comes only out of a [`Verdict`], and a verdict only out
//! of a comparison ([`Verdict::judge`], [`Verdict::cancels`], [`Verdict::by_exception`] and
//! their combinations [`Verdict::all`], [`Verdict::any`]): their fields are private to this module, so a row cannot state its
//! verdict as a literal.
//!
//! ```compile_fail,E0423
//! // Outside this module a status cannot be written down, only obtained from a comparison.
//! let s = cosim_papers::design::judge::Status(cosim_papers::design::judge::Outcome::Match);
//! ```

use serde::Serialize;

/// Rule 2's fraction: a condition "= 0" holds when its residual is at most this share of the
/// term it has to cancel. A convention (see [`RULE`]), one for all four papers.
pub const CANCEL_FRACTION: f64 = 0.05;

/// The rule as rendered into the report (this module's documentation is the same text).
pub const RULE: &str = include_str!("rule.md");

/// Relative slack on the half-unit bound: a decimal literal's binary value, and ours, carry
/// rounding of order 1e-16; 1e-9 keeps a value printed as exactly half a unit off on the
/// inclusive side without widening any printed precision measurably.
const SLACK: f64 = 1e-9;

/// A printed literal that is not a decimal number (a programming error in a paper's module).
#[derive(Debug, thiserror::Error)]
#[error(
    "printed literal {literal:?} is not a decimal number (digits, an optional point and an \
     optional e-exponent): write the paper's number as printed, its unit outside the literal"
)]
pub struct LiteralError {
    /// The literal as written in the paper's module.
    pub literal: String,
}

/// A number as the paper prints it: the literal, its value and the precision it carries.
#[derive(Clone, Debug, PartialEq)]
pub struct Printed {
    literal: &'static str,
    value: f64,
    half_unit: f64,
    /// For an integer with trailing zeros, half a unit of its last non-zero digit.
    loose_half_unit: Option<f64>,
}

impl Printed {
    /// Parses `literal` (`"22.515"`, `"250"`, `"8.7029e-4"`) and derives its precision.
    pub fn new(literal: &'static str) -> Result<Self, LiteralError> {
        let bad = || LiteralError {
            literal: literal.to_owned(),
        };
        let (mantissa, exp) = match literal.split_once(['e', 'E']) {
            Some((m, e)) => (m, e.parse::<i32>().map_err(|_| bad())?),
            None => (literal, 0),
        };
        let digits = mantissa.strip_prefix('-').unwrap_or(mantissa);
        let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
        let all_digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
        if int.is_empty() || !all_digits(int) || !all_digits(frac) {
            return Err(bad());
        }
        let value: f64 = literal.parse().map_err(|_| bad())?;
        let decimals = i32::try_from(frac.len()).map_err(|_| bad())?;
        let half_unit = 0.5 * 10f64.powi(exp - decimals);
        let zeros = int.bytes().rev().take_while(|&b| b == b'0').count();
        let integer = frac.is_empty() && !mantissa.contains('.') && exp == 0;
        let loose_half_unit = (integer && value != 0.0 && zeros > 0)
            .then(|| 0.5 * 10f64.powi(i32::try_from(zeros).unwrap_or(0)));
        Ok(Self {
            literal,
            value,
            half_unit,
            loose_half_unit,
        })
    }

    /// The literal as printed.
    pub fn literal(&self) -> &'static str {
        self.literal
    }

    /// Its value.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Half a unit of its last printed digit.
    pub fn half_unit(&self) -> f64 {
        self.half_unit
    }

    fn admits(&self, ours: f64, half: f64) -> bool {
        (ours - self.value).abs() <= half * (1.0 + SLACK)
    }
}

/// The printed literals of one row, joined as the report shows them.
pub fn literals(ps: &[Printed]) -> String {
    ps.iter()
        .map(Printed::literal)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A way of judging a printed statement that is not a number, with its reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exception {
    /// "none", "without overshoot": an absence stated in words.
    PrintedAbsence,
}

impl Exception {
    /// Every exception, for the report's header.
    pub const ALL: [Exception; 1] = [Exception::PrintedAbsence];

    /// Its name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Exception::PrintedAbsence => "printed absence",
        }
    }

    /// Why it is judged this way, and how.
    pub fn reason(self) -> &'static str {
        match self {
            Exception::PrintedAbsence => {
                "\"none\" or \"without overshoot\" carries no digits. It is read as 0 % at whole-percent \
                 precision, the resolution at which paper 000 quotes its overshoot (\"30%\", read off a \
                 step response): ours matches when it is below 0.5 %."
            }
        }
    }

    /// Ours, as a percentage, against the exception's bound.
    fn admits(self, ours: f64) -> bool {
        match self {
            Exception::PrintedAbsence => ours.abs() < 0.5,
        }
    }
}

/// The outcome of a comparison, with what the comparison found worth saying.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    holds: bool,
    remarks: Vec<String>,
}

impl Verdict {
    /// Rule 1: ours against one printed number at its printed precision.
    pub fn judge(printed: &Printed, ours: f64) -> Verdict {
        let holds = printed.admits(ours, printed.half_unit);
        let mut remarks = Vec::new();
        if !holds {
            let loose = printed.loose_half_unit.filter(|&h| printed.admits(ours, h));
            remarks.push(match loose {
                Some(h) => format!(
                    "{} ± {} excludes {}; read to its leading digits ({} ± {}) it would match.",
                    printed.literal,
                    short(printed.half_unit),
                    beside(ours, printed.half_unit),
                    printed.literal,
                    short(h)
                ),
                None => format!(
                    "{} ± {} excludes {}.",
                    printed.literal,
                    short(printed.half_unit),
                    beside(ours, printed.half_unit)
                ),
            });
        }
        Verdict { holds, remarks }
    }

    /// Rule 1 for each (printed, ours) pair; rule 3: the row holds when every pair does.
    pub fn judge_each<'a>(pairs: impl IntoIterator<Item = (&'a Printed, f64)>) -> Verdict {
        Verdict::all(pairs.into_iter().map(|(p, o)| Verdict::judge(p, o)))
    }

    /// Rule 2: a condition "= 0" whose residual is `residual`, against the `term` it has to
    /// cancel.
    pub fn cancels(residual: f64, term: f64) -> Verdict {
        let share = residual.abs() / term.abs();
        let holds = share <= CANCEL_FRACTION;
        let remark = format!(
            "Residual {} = {:.2} % of the term it cancels ({}); the rule allows {} %.",
            short(residual),
            100.0 * share,
            short(term),
            100.0 * CANCEL_FRACTION
        );
        Verdict {
            holds,
            remarks: vec![remark],
        }
    }

    /// Rule 4: a printed statement judged by a named exception.
    pub fn by_exception(exception: Exception, ours: f64) -> Verdict {
        Verdict {
            holds: exception.admits(ours),
            remarks: vec![format!("Judged by the exception \"{}\".", exception.name())],
        }
    }

    /// Rule 3: every verdict holds (an empty set holds vacuously: pass at least one).
    pub fn all(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
        verdicts.into_iter().fold(
            Verdict {
                holds: true,
                remarks: Vec::new(),
            },
            |acc, v| Verdict {
                holds: acc.holds && v.holds,
                remarks: [acc.remarks, v.remarks].concat(),
            },
        )
    }

    /// Rule 3: one computed solution among several matches. No solution is a mismatch.
    pub fn any(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let vs: Vec<Verdict> = verdicts.into_iter().collect();
        let holds = vs.iter().any(|v| v.holds);
        let remarks = match (holds, vs.len()) {
            (true, _) => Vec::new(),
            (false, 0) => vec!["No computed solution to compare with the printed values.".into()],
            (false, 1) => vec!["The computed solution does not match every printed value.".into()],
            (false, n) => vec![format!(
                "None of the {n} computed solutions matches every printed value."
            )],
        };
        Verdict { holds, remarks }
    }

    /// Whether the printed statement holds.
    pub fn holds(&self) -> bool {
        self.holds
    }

    /// What the comparison found worth saying (bounds that excluded ours, residuals).
    pub fn remarks(&self) -> &[String] {
        &self.remarks
    }
}

/// Ours beside a printed literal: one decimal more than the literal's precision, so that the
/// digit that excludes it shows.
fn beside(ours: f64, half_unit: f64) -> String {
    if !ours.is_finite() {
        return short(ours);
    }
    let decimals = (-half_unit.log10()).ceil().max(0.0);
    format!("{ours:.*}", decimals as usize)
}

/// A number in the remarks: 4 significant digits, without float noise.
fn short(x: f64) -> String {
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    let s = format!("{x:.3e}");
    let v = s.parse::<f64>().unwrap_or(x);
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The four kinds of row, for reading a [`Status`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Outcome {
    /// Agrees by the rule.
    Match,
    /// Disagrees by the rule; the note gives the reason found by recomputation.
    Mismatch,
    /// Cited, not recomputable from the paper.
    Cited,
    /// Not printed in the paper; ours for reference.
    NotPrinted,
}

impl Outcome {
    /// As the report writes it.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Match => "match",
            Outcome::Mismatch => "**mismatch**",
            Outcome::Cited => "cited",
            Outcome::NotPrinted => "not printed",
        }
    }
}

/// A row's status: from a [`Verdict`], or one of the two kinds of row with nothing to compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Status(Outcome);

impl Status {
    /// Which kind of row.
    pub fn outcome(self) -> Outcome {
        self.0
    }

    /// A cited value: nothing recomputed, nothing judged.
    pub(super) fn cited() -> Status {
        Status(Outcome::Cited)
    }

    /// A value the paper does not print: nothing to judge.
    pub(super) fn not_printed() -> Status {
        Status(Outcome::NotPrinted)
    }
}

impl From<&Verdict> for Status {
    fn from(v: &Verdict) -> Status {
        Status(if v.holds {
            Outcome::Match
        } else {
            Outcome::Mismatch
        })
    }
}
