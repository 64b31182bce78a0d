//! What a sweep varies: a grid (`--set KEY=V1,V2,…`, the Cartesian product) and seeded random
//! samples (`--sample KEY=uniform(a,b)` …, `--runs N`, `--seed S`, optionally a Latin
//! hypercube). The design is expanded once, into a plan ([`super::plan`]); nothing random
//! happens when the runs execute, so any machine running any shard computes the same runs.
//!
//! Every distribution is drawn the same way, by its inverse distribution function at a
//! quantile `u` in (0, 1): independent uniform `u`s for a random design, one `u` per stratum
//! (`(π(i) + v) / N` with a random permutation π and uniform `v`) for a Latin hypercube.
//! The generator is SplitMix64, written out here so that a plan does not depend on a crate's
//! version.

use toml::Value;

use cosim_scenario::overrides::{OverrideError, parse_sweep};

/// Why a design could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error(transparent)]
    Grid(#[from] OverrideError),
    #[error("--sample {text:?}: write KEY=DISTRIBUTION, e.g. plant.gain_scale.ux=uniform(0.5,2)")]
    NotAssignment { text: String },
    #[error("--sample {text:?}: {reason}")]
    Sample {
        text: String,
        reason: DistributionError,
    },
    #[error("--runs {runs}: {message}")]
    Runs { runs: usize, message: String },
    #[error("the sweep varies nothing: give --set KEY=V1,V2,… or --sample KEY=DISTRIBUTION")]
    Empty,
    #[error("'{key}' is both in --set and in --sample: vary a key one way")]
    TwiceVaried { key: String },
}

/// Why a distribution (the part of `--sample` after `=`) could not be parsed; `spec` is that
/// text, trimmed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DistributionError {
    #[error("'{spec}' is not a distribution; {}", KINDS)]
    NotADistribution { spec: String },
    #[error("'{spec}': close the parenthesis")]
    Unclosed { spec: String },
    #[error("'{spec}': the arguments must be numbers")]
    NotNumbers { spec: String },
    #[error("'{spec}': {kind} takes {count} finite numbers")]
    Arity {
        spec: String,
        kind: String,
        count: usize,
    },
    #[error("'{spec}': loguniform needs 0 < a")]
    LogUniformBound { spec: String },
    #[error("'{spec}': randint takes two integers")]
    RandIntArguments { spec: String },
    #[error(transparent)]
    Choice(#[from] OverrideError),
    #[error("unknown distribution '{kind}'; {}", KINDS)]
    Unknown { kind: String },
    #[error("'{spec}': the lower bound is above the upper one")]
    BoundsReversed { spec: String },
    #[error("'{spec}': sigma must not be negative")]
    NegativeSigma { spec: String },
}

/// A distribution of one key's values.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform in [lo, hi].
    Uniform { lo: f64, hi: f64 },
    /// Normal with mean `mu` and standard deviation `sigma`.
    Normal { mu: f64, sigma: f64 },
    /// log-uniform in [lo, hi] (lo > 0): the logarithm is uniform.
    LogUniform { lo: f64, hi: f64 },
    /// Integers lo, lo+1, …, hi, equally likely (for Integer keys such as
    /// `plant.input_delay.*`, in communication steps).
    RandInt { lo: i64, hi: i64 },
    /// One of the values, equally likely.
    Choice { values: Vec<toml::Value> },
}

impl Distribution {
    /// Parses `uniform(a,b)`, `normal(mu,sigma)`, `loguniform(a,b)`, `randint(a,b)` or
    /// `choice(v1,v2,…)` (values as in `--set`).
    pub fn parse(spec: &str) -> Result<Self, DistributionError> {
        use DistributionError as E;
        let spec = spec.trim();
        let at = || spec.to_string();
        let (name, rest) = spec
            .split_once('(')
            .ok_or_else(|| E::NotADistribution { spec: at() })?;
        let args = rest
            .strip_suffix(')')
            .ok_or_else(|| E::Unclosed { spec: at() })?;
        let numbers = |n: usize| -> Result<Vec<f64>, DistributionError> {
            let v: Vec<f64> = args
                .split(',')
                .map(|a| a.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| E::NotNumbers { spec: at() })?;
            if v.len() != n || v.iter().any(|x| !x.is_finite()) {
                return Err(E::Arity {
                    spec: at(),
                    kind: name.into(),
                    count: n,
                });
            }
            Ok(v)
        };
        let d = match name.trim() {
            "uniform" => {
                let v = numbers(2)?;
                Self::Uniform { lo: v[0], hi: v[1] }
            }
            "normal" => {
                let v = numbers(2)?;
                Self::Normal {
                    mu: v[0],
                    sigma: v[1],
                }
            }
            "loguniform" => {
                let v = numbers(2)?;
                if v[0] <= 0.0 {
                    return Err(E::LogUniformBound { spec: at() });
                }
                Self::LogUniform { lo: v[0], hi: v[1] }
            }
            "randint" => {
                let v: Vec<i64> = args
                    .split(',')
                    .map(|a| a.trim().parse::<i64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| E::RandIntArguments { spec: at() })?;
                if v.len() != 2 {
                    return Err(E::RandIntArguments { spec: at() });
                }
                Self::RandInt { lo: v[0], hi: v[1] }
            }
            "choice" => {
                let (_, values) = parse_sweep(&format!("k={args}"))?;
                Self::Choice { values }
            }
            other => return Err(E::Unknown { kind: other.into() }),
        };
        match &d {
            Self::Uniform { lo, hi } | Self::LogUniform { lo, hi } if lo > hi => {
                Err(E::BoundsReversed { spec: at() })
            }
            Self::RandInt { lo, hi } if lo > hi => Err(E::BoundsReversed { spec: at() }),
            Self::Normal { sigma, .. } if *sigma < 0.0 => Err(E::NegativeSigma { spec: at() }),
            _ => Ok(d),
        }
    }

    /// The value at quantile `u` ∈ (0, 1): the inverse distribution function.
    pub fn at(&self, u: f64) -> Value {
        match self {
            Self::Uniform { lo, hi } => Value::Float(lo + (hi - lo) * u),
            Self::Normal { mu, sigma } => Value::Float(mu + sigma * normal_quantile(u)),
            Self::LogUniform { lo, hi } => {
                Value::Float((lo.ln() + (hi.ln() - lo.ln()) * u).exp().clamp(*lo, *hi))
            }
            Self::RandInt { lo, hi } => {
                let n = (hi - lo + 1) as f64;
                Value::Integer((lo + (u * n) as i64).min(*hi))
            }
            Self::Choice { values } => {
                let i = ((u * values.len() as f64) as usize).min(values.len() - 1);
                values[i].clone()
            }
        }
    }
}

const KINDS: &str = "write uniform(a,b), normal(mu,sigma), loguniform(a,b), randint(a,b) or \
                     choice(v1,v2,…)";

/// A sweep's design, as parsed from the command line.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Design {
    /// `--set` axes: every combination is run.
    pub grid: Vec<(String, Vec<Value>)>,
    /// `--sample` keys.
    pub samples: Vec<(String, Distribution)>,
    /// Random runs per grid point (`--runs`).
    pub runs: usize,
    pub seed: u64,
    /// Latin-hypercube sampling instead of independent draws.
    pub lhs: bool,
}

impl Design {
    /// Parses the `--set` and `--sample` texts.
    pub fn parse(
        set: &[String],
        sample: &[String],
        runs: Option<usize>,
        seed: u64,
        lhs: bool,
    ) -> Result<Self, DesignError> {
        let grid: Vec<(String, Vec<Value>)> = set
            .iter()
            .map(|s| parse_sweep(s))
            .collect::<Result<_, _>>()?;
        let samples = sample
            .iter()
            .map(|text| {
                let (key, spec) = text
                    .split_once('=')
                    .ok_or_else(|| DesignError::NotAssignment { text: text.clone() })?;
                let d = Distribution::parse(spec).map_err(|reason| DesignError::Sample {
                    text: text.clone(),
                    reason,
                })?;
                Ok((key.trim().to_string(), d))
            })
            .collect::<Result<Vec<_>, DesignError>>()?;
        for (key, _) in &samples {
            if grid.iter().any(|(k, _)| k == key) {
                return Err(DesignError::TwiceVaried { key: key.clone() });
            }
        }
        let runs = match (runs, samples.is_empty()) {
            (Some(0), _) => {
                return Err(DesignError::Runs {
                    runs: 0,
                    message: "give at least one run".into(),
                });
            }
            (Some(n), true) => {
                return Err(DesignError::Runs {
                    runs: n,
                    message: "random runs need --sample KEY=DISTRIBUTION".into(),
                });
            }
            (Some(n), false) => n,
            (None, false) => 100,
            (None, true) => 0,
        };
        if grid.is_empty() && samples.is_empty() {
            return Err(DesignError::Empty);
        }
        Ok(Self {
            grid,
            samples,
            runs,
            seed,
            lhs,
        })
    }

    /// The varied keys, grid first.
    pub fn keys(&self) -> Vec<String> {
        self.grid
            .iter()
            .map(|(k, _)| k.clone())
            .chain(self.samples.iter().map(|(k, _)| k.clone()))
            .collect()
    }

    /// The nominal runs of a random design: each grid point (or the scenario as it is, when
    /// there is no grid) without random perturbation, in the order of the grid's keys.
    pub fn nominals(&self) -> impl Iterator<Item = Vec<Value>> + '_ {
        let points = if self.samples.is_empty() {
            0
        } else {
            self.grid.iter().map(|(_, v)| v.len()).product()
        };
        (0..points).map(|g| grid_point(&self.grid, g))
    }

    /// The number of runs [`value_rows`](Self::value_rows) gives.
    pub fn run_count(&self) -> usize {
        let points: usize = self.grid.iter().map(|(_, v)| v.len()).product();
        if self.samples.is_empty() {
            points
        } else {
            points * self.runs
        }
    }

    /// The runs' values, in the order of [`keys`](Self::keys): every grid point (the last
    /// axis varying fastest) with the same `runs` random samples (common random numbers, so
    /// that grid points compare on equal perturbations). Made one run at a time, so that a
    /// plan of any size is written without being held: independent draws jump the generator
    /// straight to their position; a Latin hypercube keeps its strata (8 bytes per run and
    /// sampled key), which no design can avoid.
    pub fn value_rows(&self) -> impl Iterator<Item = Vec<Value>> + '_ {
        let lhs = self.lhs.then(|| self.latin_hypercube());
        let draws = if self.samples.is_empty() {
            1
        } else {
            self.runs
        };
        (0..self.run_count()).map(move |i| {
            let mut row = grid_point(&self.grid, i / draws);
            for (j, (_, d)) in self.samples.iter().enumerate() {
                let r = i % draws;
                let u = match &lhs {
                    Some(q) => q[j][r],
                    // The r-th draw of key j is the (j·runs + r + 1)-th of the stream.
                    None => SplitMix64::at(self.seed, (j * self.runs + r) as u64).open_unit(),
                };
                row.push(d.at(u));
            }
            row
        })
    }

    /// Every run's values at once (for tests and small designs).
    #[cfg(test)]
    pub fn expand(&self) -> Vec<Vec<Value>> {
        self.value_rows().collect()
    }

    /// quantiles[key][run] of a Latin hypercube: each key's `runs` strata shuffled, and a
    /// uniform draw within each.
    fn latin_hypercube(&self) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64(self.seed);
        let n = self.runs;
        self.samples
            .iter()
            .map(|_| {
                let mut strata: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = (rng.next_unit() * (i + 1) as f64) as usize;
                    strata.swap(i, j.min(i));
                }
                strata
                    .into_iter()
                    .map(|s| (s as f64 + rng.next_open_unit()) / n as f64)
                    .collect()
            })
            .collect()
    }
}

/// The `g`-th point of the grid, the last axis varying fastest.
fn grid_point(axes: &[(String, Vec<Value>)], mut g: usize) -> Vec<Value> {
    let mut point: Vec<Value> = axes
        .iter()
        .rev()
        .map(|(_, values)| {
            let v = values[g % values.len()].clone();
            g /= values.len();
            v
        })
        .collect();
    point.reverse();
    point
}

/// SplitMix64 (Steele, Lea and Flood 2014): small, fast, and fixed forever.
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator after `n` draws from `seed`: its state only counts (`seed + n·γ`).
    fn at(seed: u64, n: u64) -> Self {
        Self(seed.wrapping_add(n.wrapping_mul(0x9E37_79B9_7F4A_7C15)))
    }

    /// The next draw as [`next_open_unit`](Self::next_open_unit), by value.
    fn open_unit(mut self) -> f64 {
        self.next_open_unit()
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 random bits.
    fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in (0, 1): the midpoints of the 2⁵³ cells, so the normal quantile is finite.
    fn next_open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
}

/// The standard normal quantile Φ⁻¹(u), by Acklam's rational approximation (relative error
/// below 1.2e-9), far finer than any perturbation study resolves.
pub fn normal_quantile(u: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if u < LOW {
        tail((-2.0 * u.ln()).sqrt())
    } else if u > 1.0 - LOW {
        -tail((-2.0 * (1.0 - u).ln()).sqrt())
    } else {
        let q = u - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats(values: &[Vec<Value>], k: usize) -> Vec<f64> {
        values
            .iter()
            .map(|v| v[k].as_float().unwrap_or(f64::NAN))
            .collect()
    }

    #[test]
    fn a_jump_lands_where_the_draws_in_turn_do() {
        let mut rng = SplitMix64(42);
        for n in 0..100 {
            assert_eq!(SplitMix64::at(42, n).open_unit(), rng.next_open_unit());
        }
    }

    #[test]
    fn the_grid_varies_its_last_axis_fastest() {
        let d = Design::parse(&["a=1,2".into(), "b=3,4,5".into()], &[], None, 0, false)
            .unwrap_or_default();
        let ints: Vec<Vec<i64>> = d
            .expand()
            .iter()
            .map(|r| r.iter().filter_map(Value::as_integer).collect())
            .collect();
        let want = [[1, 3], [1, 4], [1, 5], [2, 3], [2, 4], [2, 5]];
        assert_eq!(ints, want.map(Vec::from).to_vec());
        assert_eq!(d.run_count(), 6);
    }

    #[test]
    fn normal_quantile_matches_known_values() {
        // Φ⁻¹ at 0.975, 0.5, 0.001 (scipy.stats.norm.ppf).
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-8);
        assert!(normal_quantile(0.5).abs() < 1e-15);
        assert!((normal_quantile(0.001) + 3.090_232_306_167_813_5).abs() < 1e-8);
    }

    #[test]
    fn the_same_seed_gives_the_same_runs_and_another_seed_others() {
        let d = |seed| {
            Design::parse(&[], &["a=uniform(0,1)".into()], Some(5), seed, false)
                .unwrap_or_default()
                .expand()
        };
        assert_eq!(d(1), d(1));
        assert_ne!(d(1), d(2));
    }

    #[test]
    fn latin_hypercube_puts_one_run_in_every_stratum() {
        let n = 50;
        let d = Design::parse(
            &[],
            &["a=uniform(0,1)".into(), "b=uniform(10,20)".into()],
            Some(n),
            3,
            true,
        )
        .unwrap_or_default();
        let runs = d.expand();
        for (k, (lo, width)) in [(0.0, 1.0), (10.0, 10.0)].into_iter().enumerate() {
            let mut strata: Vec<usize> = floats(&runs, k)
                .iter()
                .map(|x| ((x - lo) / width * n as f64) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "key {k}");
        }
    }

    #[test]
    fn distributions_stay_in_their_support() {
        let d = Design::parse(
            &[],
            &[
                "g=loguniform(1,8)".into(),
                "n=randint(0,20)".into(),
                "c=choice(1,\"x\",true)".into(),
            ],
            Some(400),
            9,
            false,
        )
        .unwrap_or_default();
        let runs = d.expand();
        assert!(floats(&runs, 0).iter().all(|g| (1.0..=8.0).contains(g)));
        let ints: Vec<i64> = runs.iter().filter_map(|r| r[1].as_integer()).collect();
        assert_eq!(ints.len(), 400);
        assert!(ints.iter().all(|n| (0..=20).contains(n)));
        assert!(
            ints.contains(&0) && ints.contains(&20),
            "both ends are drawn"
        );
        for want in [
            Value::Integer(1),
            Value::String("x".into()),
            Value::Boolean(true),
        ] {
            assert!(runs.iter().any(|r| r[2] == want), "{want} drawn");
        }
    }

    #[test]
    fn grid_points_share_the_random_samples() {
        let d = Design::parse(
            &["k=1,2".into()],
            &["a=normal(0,1)".into()],
            Some(3),
            4,
            false,
        )
        .unwrap_or_default();
        let runs = d.expand();
        assert_eq!(runs.len(), 6);
        assert_eq!(runs[0][1], runs[3][1]);
        assert_eq!(runs[2][1], runs[5][1]);
    }

    #[test]
    fn bad_designs_say_what_to_write() {
        let e = |set: &[&str], sample: &[&str], runs| {
            let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
            let sample: Vec<String> = sample.iter().map(|s| s.to_string()).collect();
            Design::parse(&set, &sample, runs, 0, false)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        assert!(e(&[], &["a=gauss(0,1)"], None).contains("unknown distribution 'gauss'"));
        assert!(e(&[], &["a=uniform(2,1)"], None).contains("lower bound is above"));
        assert!(e(&[], &["a=loguniform(0,1)"], None).contains("0 < a"));
        assert!(e(&[], &["uniform(0,1)"], None).contains("KEY=DISTRIBUTION"));
        assert!(e(&["a=1,2"], &["a=uniform(0,1)"], None).contains("vary a key one way"));
        assert!(e(&["a=1"], &[], Some(3)).contains("need --sample"));
        assert!(e(&[], &[], None).contains("varies nothing"));
    }
}
