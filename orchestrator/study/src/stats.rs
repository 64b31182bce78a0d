//! Order statistics of a metric over the runs.

/// Minimum, 5/50/95 % percentiles and maximum of `n` values (`None` when there are none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quantiles {
    pub n: usize,
    pub min: Option<f64>,
    pub p5: Option<f64>,
    pub p50: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
}

/// The quantiles of `values` (sorted in place; non-finite values are not expected: the
/// results keep them as missing).
pub fn quantiles(values: &mut [f64]) -> Quantiles {
    values.sort_by(f64::total_cmp);
    let at = |p| percentile(values, p);
    Quantiles {
        n: values.len(),
        min: values.first().copied(),
        p5: at(5.0),
        p50: at(50.0),
        p95: at(95.0),
        max: values.last().copied(),
    }
}

/// The `p` % percentile of sorted values, interpolating linearly between the two closest
/// ranks (the definition of numpy's default, `method="linear"`).
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let rank = p / 100.0 * (n - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let w = rank - lo as f64;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_as_numpy_computes_them() {
        // numpy.percentile([1, 2, 3, 4, 10], [5, 50, 95]) = [1.2, 3.0, 8.8].
        let q = quantiles(&mut [10.0, 2.0, 4.0, 1.0, 3.0]);
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-12);
        assert!(
            close(q.p5, 1.2) && close(q.p50, 3.0) && close(q.p95, 8.8),
            "{q:?}"
        );
        assert_eq!((q.min, q.max, q.n), (Some(1.0), Some(10.0), 5));
        assert_eq!(quantiles(&mut []), Quantiles::default());
    }
}
