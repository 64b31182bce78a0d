//! What a claim's verdict is made of: [`Check`]s, each the outcome of comparing measured values
//! with a threshold or with each other, and the [`Verdict`] built from one.
//!
//! Both types keep their field private to this module, so the paper modules cannot write a
//! verdict by hand: `Verdict::judge` takes a `Check`, and a `Check` exists only as the result of
//! a comparison (or of combining comparisons). `tests::no_claim_is_written_by_hand` scans the
//! paper modules for the variant names as well.

/// The outcome of a comparison of measured values: the only thing a [`Verdict`] is made of.
/// A NaN never passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub struct Check(bool);

impl Check {
    /// `measured ≤ limit`.
    pub fn at_most(measured: f64, limit: f64) -> Self {
        Self(measured <= limit)
    }

    /// `measured < limit`.
    pub fn below(measured: f64, limit: f64) -> Self {
        Self(measured < limit)
    }

    /// `measured > limit`.
    pub fn above(measured: f64, limit: f64) -> Self {
        Self(measured > limit)
    }

    /// `|measured − target| ≤ tolerance`.
    pub fn within(measured: f64, target: f64, tolerance: f64) -> Self {
        Self((measured - target).abs() <= tolerance)
    }

    /// A count compared with the count required (e.g. closed-loop poles in the right half plane
    /// against none).
    pub fn count_is(count: usize, required: usize) -> Self {
        Self(count == required)
    }

    /// Every check passes (an empty set passes).
    pub fn all(checks: impl IntoIterator<Item = Self>) -> Self {
        Self(checks.into_iter().all(|c| c.0))
    }

    /// At least one check passes.
    pub fn any(checks: impl IntoIterator<Item = Self>) -> Self {
        Self(checks.into_iter().any(|c| c.0))
    }

    pub fn and(self, other: Self) -> Self {
        Self(self.0 && other.0)
    }

    pub fn or(self, other: Self) -> Self {
        Self(self.0 || other.0)
    }

    /// Whether the comparison passed (for the text that depends on it).
    pub fn holds(self) -> bool {
        self.0
    }
}

impl std::ops::Not for Check {
    type Output = Self;

    fn not(self) -> Self {
        Self(!self.0)
    }
}

/// What a verdict says; read through [`Verdict::outcome`], never a way to make one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Holds,
    DoesNotHold,
    /// Our set-up cannot test it (the text says why).
    NotComparable,
}

/// A claim's verdict: made only by [`Verdict::judge`] from the co-simulation's [`Check`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Verdict(Outcome);

impl Verdict {
    /// The verdict of the co-simulation's check; `None` when the co-simulation cannot test the
    /// claim.
    pub fn judge(cosim: Option<Check>) -> Self {
        Self(match cosim {
            Some(Check(true)) => Outcome::Holds,
            Some(Check(false)) => Outcome::DoesNotHold,
            None => Outcome::NotComparable,
        })
    }

    pub fn outcome(self) -> Outcome {
        self.0
    }

    pub(super) fn text(self) -> &'static str {
        match self.0 {
            Outcome::Holds => "holds",
            Outcome::DoesNotHold => "**does not hold**",
            Outcome::NotComparable => "not comparable",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_verdict_follows_its_comparison_and_nan_never_passes() {
        assert_eq!(
            Verdict::judge(Some(Check::at_most(0.1, 0.2))).outcome(),
            Outcome::Holds
        );
        assert_eq!(
            Verdict::judge(Some(Check::at_most(0.3, 0.2))).outcome(),
            Outcome::DoesNotHold
        );
        assert_eq!(Verdict::judge(None).outcome(), Outcome::NotComparable);
        for c in [
            Check::at_most(f64::NAN, 1.0),
            Check::below(f64::NAN, 1.0),
            Check::above(f64::NAN, 1.0),
            Check::within(f64::NAN, 0.0, 1.0),
        ] {
            assert!(!c.holds());
        }
        assert!(Check::all([]).holds() && !Check::any([]).holds());
        assert!(!Check::all([Check::below(1.0, 2.0), Check::below(3.0, 2.0)]).holds());
    }
}
