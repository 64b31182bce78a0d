//! Merging shard folders into one result: `sweep.csv` (one row per run, in plan order),
//! `summary.csv` and `summary.md` (per metric: min, 5/50/95 % percentiles, max and the
//! failure rate; outcome counts; the worst runs with their parameters), `envelope.svg` (the
//! band of the measured signal over all finished runs, the nominal run on top) and, for
//! sweeps of a few runs, `sweep.svg` (every run overlaid).
//!
//! The merge reads one result at a time: what it holds grows with the number of runs only by
//! a few numbers per run (the metric values whose percentiles it computes).

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::StudyError;
use super::execute::{FIELDS, RESULT, RunOutcome, RunResult, result_files};
use super::plan::{Overrides, Plan};
use super::stats::{Quantiles, quantiles};
use crate::plot::{Curve, EnvelopePanel, plot_envelope, plot_overlay};

/// Runs of at most this many get `sweep.svg`, every run overlaid.
const OVERLAY_RUNS: usize = 24;
/// Rows of the worst-runs table.
const WORST: usize = 10;
/// The IAE's place in [`FIELDS`].
const IAE: usize = 4;
/// Columns of the envelope: those of the stored curves, so that each run column fills one.
const ENVELOPE_COLUMNS: usize = super::execute::CURVE_COLUMNS as usize;

/// One run as the merge saw it (for the command's table, when the sweep is small).
#[derive(Debug, Clone)]
pub struct MergedRun {
    pub id: String,
    pub overrides: Overrides,
    /// `finished`, `unstable`, `fmu-failed`, `failed` or `not run`.
    pub outcome: String,
    pub reason: Option<String>,
    /// The first metric entry's values ([`FIELDS`] order), if any.
    pub first_metric: Option<(String, Vec<Option<f64>>)>,
}

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct MergeReport {
    pub plan: Plan,
    pub runs: usize,
    /// Runs by outcome.
    pub outcomes: BTreeMap<String, usize>,
    pub csv: PathBuf,
    pub summary: PathBuf,
    pub envelope: Option<PathBuf>,
    /// Every run, when there are at most [`OVERLAY_RUNS`] (for a table on the terminal).
    pub table: Vec<MergedRun>,
}

impl MergeReport {
    /// Runs that did not finish.
    pub fn not_finished(&self) -> usize {
        self.runs - self.outcomes.get("finished").copied().unwrap_or(0)
    }
}

/// Merges the shard folders `dirs` into `out`. With `allow_missing` (a local sweep that was
/// interrupted), runs without a result are rows `not run`; otherwise they are an error.
pub fn merge(dirs: &[PathBuf], out: &Path, allow_missing: bool) -> Result<MergeReport, StudyError> {
    let Some(first) = dirs.first() else {
        return Err(StudyError::NoShards);
    };
    let plan = Plan::load(&first.join("plan.json")).map_err(|e| match e {
        StudyError::Read { .. } => StudyError::NotShard {
            folder: first.clone(),
        },
        e => e,
    })?;
    // Pass 1: which folder holds each run (by its position in the plan); every problem at
    // once. Only a folder index per run is kept.
    let index: HashMap<&str, usize> = plan
        .runs
        .iter()
        .enumerate()
        .map(|(k, r)| (r.id.as_str(), k))
        .collect();
    let mut found: Vec<Option<usize>> = vec![None; plan.runs.len()];
    let mut folders: Vec<&PathBuf> = Vec::new();
    let mut problems: Vec<String> = Vec::new();
    let mut shards: BTreeSet<String> = BTreeSet::new();
    let mut t_end: f64 = 0.0;
    // The metric entries (signal, unit), from the first result that has them: the scenario
    // gives every run the same.
    let mut names: Option<Vec<(String, String)>> = None;
    let mut seen_dirs = BTreeSet::new();
    for dir in dirs {
        if !seen_dirs.insert(std::path::absolute(dir).unwrap_or_else(|_| dir.clone())) {
            continue;
        }
        match Plan::load(&dir.join("plan.json")) {
            Ok(p) if p.plan_sha256 == plan.plan_sha256 => {}
            Ok(_) => {
                problems.push(format!(
                    "'{}' holds the runs of another plan than '{}'",
                    dir.display(),
                    first.display()
                ));
                continue;
            }
            Err(StudyError::Read { .. }) => {
                return Err(StudyError::NotShard {
                    folder: dir.clone(),
                });
            }
            Err(e) => return Err(e),
        }
        let d = folders.len();
        folders.push(dir);
        for file in result_files(dir)? {
            let file = file?;
            let r = RunResult::load(&file)?;
            let k = match index.get(r.id.as_str()) {
                Some(&k) if r.plan_sha256 == plan.plan_sha256 => k,
                _ => {
                    problems.push(format!(
                        "foreign run '{}' (of plan {})",
                        file.display(),
                        short(&r.plan_sha256)
                    ));
                    continue;
                }
            };
            for c in &r.curves {
                t_end = c.t.iter().map(|&t| f64::from(t)).fold(t_end, f64::max);
            }
            if !shards.contains(&r.shard) {
                shards.insert(r.shard.clone());
            }
            if names.is_none() && !r.metrics.is_empty() {
                names = Some(
                    r.metrics
                        .iter()
                        .map(|m| (m.signal.clone(), m.unit.clone()))
                        .collect(),
                );
            }
            if let Some(other) = found[k].replace(d) {
                problems.push(format!(
                    "run '{}' twice: '{}' and '{}'",
                    r.id,
                    folders[other].join(&r.id).display(),
                    file.display()
                ));
            }
        }
    }
    // Directory order is the filesystem's: sort, so the message is the same everywhere.
    problems.sort();
    let missing: Vec<&str> = plan
        .runs
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .map(|(r, _)| r.id.as_str())
        .collect();
    if !missing.is_empty() && !allow_missing {
        problems.push(missing_problem(&plan, &missing, &shards));
    }
    if !problems.is_empty() {
        return Err(StudyError::Merge {
            problems: problems.join("; "),
        });
    }

    std::fs::create_dir_all(out).map_err(|source| StudyError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let csv_path = out.join("sweep.csv");
    let names = names.unwrap_or_default();
    let mut csv = CsvOut::create(&csv_path, &plan.keys, &names)?;
    // [metric][field][run]
    let mut values: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); FIELDS.len()]; names.len()];
    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
    // Per run: its position in the plan, whether it finished, and each metric's IAE.
    let mut iae: Vec<(usize, bool, Vec<Option<f64>>)> = Vec::new();
    // Per metric signal: the band over the finished runs and the nominal run's curve.
    let mut bands: Vec<Band> = names.iter().map(|_| Band::new(t_end)).collect();
    let mut nominals: Vec<Option<Curve>> = vec![None; names.len()];
    let mut overlay: Vec<Curve> = Vec::new();
    let mut table = Vec::new();
    let small = plan.runs.len() <= OVERLAY_RUNS;
    for (k, run) in plan.runs.iter().enumerate() {
        let result = match found[k] {
            Some(d) => Some(RunResult::load(&folders[d].join(&run.id).join(RESULT))?),
            None => None,
        };
        let outcome = result
            .as_ref()
            .map_or("not run", |r| r.outcome.name())
            .to_string();
        *outcomes.entry(outcome.clone()).or_default() += 1;
        if let Some(r) = &result {
            for (j, m) in r.metrics.iter().enumerate() {
                for (f, v) in m.values.iter().enumerate() {
                    if let (Some(v), Some(slot)) = (v, values.get_mut(j).and_then(|m| m.get_mut(f)))
                    {
                        slot.push(*v);
                    }
                }
            }
            for (j, c) in r.curves.iter().enumerate().take(names.len()) {
                let curve = Curve {
                    label: label(&r.overrides),
                    t: c.t.iter().map(|&t| f64::from(t)).collect(),
                    y: c.y.iter().map(|&y| f64::from(y)).collect(),
                };
                if r.outcome == RunOutcome::Finished {
                    bands[j].add(&curve);
                }
                if nominals[j].is_none() && r.id.starts_with("nominal") {
                    nominals[j] = Some(Curve {
                        label: "nominal".into(),
                        ..curve.clone()
                    });
                }
                if small && j == 0 {
                    overlay.push(curve);
                }
            }
        }
        let merged = MergedRun {
            id: run.id.clone(),
            overrides: run.overrides.clone(),
            outcome,
            reason: result.as_ref().and_then(|r| r.reason.clone()),
            first_metric: result
                .as_ref()
                .and_then(|r| r.metrics.first())
                .map(|m| (m.signal.clone(), m.values.clone())),
        };
        if let Some(r) = &result {
            iae.push((
                k,
                r.outcome == RunOutcome::Finished,
                r.metrics.iter().map(|m| m.values[IAE]).collect(),
            ));
        }
        csv.row(&plan.keys, &merged, result.as_ref(), names.len())?;
        if small {
            table.push(merged);
        }
    }
    csv.finish()?;

    let stats: Vec<Vec<Quantiles>> = values
        .iter_mut()
        .map(|fields| fields.iter_mut().map(|v| quantiles(v)).collect())
        .collect();
    let runs = plan.runs.len();
    let summary = out.join("summary.csv");
    write_summary_csv(&summary, &names, &stats, runs)?;
    let worst = worst_runs(&iae, &stats);
    write_summary_md(
        &out.join("summary.md"),
        &plan,
        &names,
        &stats,
        &outcomes,
        &worst,
        |k| {
            iae.iter()
                .find(|(i, _, _)| *i == k)
                .map(|(_, _, v)| v.clone())
                .unwrap_or_default()
        },
    )?;
    let signal = plan_signal(&names);
    let panels: Vec<EnvelopePanel> = names
        .iter()
        .zip(&bands)
        .zip(nominals)
        .filter_map(|(((signal, unit), band), nominal)| {
            Some(EnvelopePanel {
                title: format!("{signal} [{unit}]: every finished run's range, nominal on top"),
                band: band.points()?,
                band_label: format!("range of the {} finished runs", band.runs),
                nominal,
            })
        })
        .collect();
    let envelope = if panels.is_empty() {
        None
    } else {
        let path = out.join("envelope.svg");
        plot_envelope(&panels, &path)?;
        Some(path)
    };
    if small && !overlay.is_empty() {
        plot_overlay(
            &overlay,
            &format!("{signal} across the sweep"),
            &out.join("sweep.svg"),
        )?;
    }
    Ok(MergeReport {
        plan,
        runs,
        outcomes,
        csv: csv_path,
        summary,
        envelope,
        table,
    })
}

fn plan_signal(names: &[(String, String)]) -> String {
    names.first().map_or_else(
        || "the measured signal".into(),
        |(s, u)| format!("{s} [{u}]"),
    )
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// "N runs have no result: run-3, run-7 … (shards 1/4, 3/4 did not finish): run them, e.g.
/// `cosim sweep run plan.json --shard 1/4 --out …`".
fn missing_problem(plan: &Plan, missing: &[&str], shards: &BTreeSet<String>) -> String {
    let shown: Vec<&str> = missing.iter().take(5).copied().collect();
    let more = if missing.len() > shown.len() {
        format!(" and {} more", missing.len() - shown.len())
    } else {
        String::new()
    };
    // The shard count the results were made with, when they agree on one.
    let counts: BTreeSet<usize> = shards
        .iter()
        .filter_map(|s| s.split_once('/').and_then(|(_, n)| n.parse().ok()))
        .collect();
    let hint = match counts.iter().next() {
        Some(&n) if counts.len() == 1 => {
            let position = |id: &str| plan.runs.iter().position(|r| r.id == id);
            let lacking: BTreeSet<usize> = missing
                .iter()
                .filter_map(|id| position(id))
                .map(|k| k % n)
                .collect();
            let list: Vec<String> = lacking.iter().map(|i| format!("{i}/{n}")).collect();
            format!(
                " (from shard {}): run it again, e.g. `cosim sweep run PLAN --shard {} --out DIR`, \
                 and merge its folder too",
                list.join(", "),
                list.first().map_or("I/N", String::as_str)
            )
        }
        _ => ": run the shards that hold them, and merge all their folders".into(),
    };
    format!(
        "{} of {} runs have no result: {}{more}{hint}",
        missing.len(),
        plan.runs.len(),
        shown.join(", ")
    )
}

/// A swept value as text: floats in Rust's shortest round-trip form (`1e300`, not 301
/// digits), strings without TOML's quotes.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x:?}"),
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `key=value …`, each key shortened to its last segment, or to its last two where the last
/// one is not unique (`gain_scale.ux`, `input_delay.ux`).
pub fn label(overrides: &Overrides) -> String {
    if overrides.is_empty() {
        return "nominal".into();
    }
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let short = |k: &str| {
        let l = last(k);
        if overrides.keys().filter(|o| last(o) == l).count() > 1 {
            let mut parts = k.rsplitn(3, '.');
            let (a, b) = (parts.next().unwrap_or(k), parts.next());
            b.map_or_else(|| a.to_string(), |b| format!("{b}.{a}"))
        } else {
            l
        }
    };
    overrides
        .iter()
        .map(|(k, v)| format!("{}={}", short(k), value_text(v)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The minimum and maximum of the finished runs' curves per time column.
struct Band {
    t_end: f64,
    runs: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Band {
    fn new(t_end: f64) -> Self {
        Self {
            t_end,
            runs: 0,
            lo: vec![f64::INFINITY; ENVELOPE_COLUMNS],
            hi: vec![f64::NEG_INFINITY; ENVELOPE_COLUMNS],
        }
    }

    fn add(&mut self, c: &Curve) {
        if self.t_end <= 0.0 {
            return;
        }
        self.runs += 1;
        for (&t, &y) in c.t.iter().zip(&c.y) {
            let k = ((t / self.t_end) * ENVELOPE_COLUMNS as f64) as usize;
            let k = k.min(ENVELOPE_COLUMNS - 1);
            self.lo[k] = self.lo[k].min(y);
            self.hi[k] = self.hi[k].max(y);
        }
    }

    /// `(t, min, max)` of the columns some run reached.
    fn points(&self) -> Option<Vec<(f64, f64, f64)>> {
        let w = self.t_end / ENVELOPE_COLUMNS as f64;
        let points: Vec<(f64, f64, f64)> = (0..ENVELOPE_COLUMNS)
            .filter(|&k| self.lo[k] <= self.hi[k])
            .map(|k| ((k as f64 + 0.5) * w, self.lo[k], self.hi[k]))
            .collect();
        (points.len() >= 2).then_some(points)
    }
}

/// `sweep.csv`, written row by row.
struct CsvOut {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl CsvOut {
    /// Creates the file and writes the header.
    fn create(
        path: &Path,
        keys: &[String],
        metrics: &[(String, String)],
    ) -> Result<Self, StudyError> {
        let file = std::fs::File::create(path).map_err(|source| StudyError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        let mut csv = Self {
            path: path.to_path_buf(),
            out: std::io::BufWriter::new(file),
        };
        let mut h: Vec<String> = vec!["run".into()];
        h.extend(keys.iter().map(|k| field(k)));
        h.extend(["outcome".into(), "reason".into()]);
        for (signal, _) in metrics {
            h.extend(FIELDS.iter().map(|f| field(&format!("{signal} {f}"))));
        }
        h.push("wall [s]".into());
        csv.out
            .write_all((h.join(",") + "\n").as_bytes())
            .map_err(csv.io())?;
        Ok(csv)
    }

    fn io(&self) -> impl Fn(std::io::Error) -> StudyError + '_ {
        |source| StudyError::Write {
            path: self.path.clone(),
            source,
        }
    }

    fn row(
        &mut self,
        keys: &[String],
        run: &MergedRun,
        result: Option<&RunResult>,
        n_metrics: usize,
    ) -> Result<(), StudyError> {
        let mut r: Vec<String> = vec![field(&run.id)];
        r.extend(
            keys.iter()
                .map(|k| run.overrides.get(k).map(value_text).unwrap_or_default())
                .map(|v| field(&v)),
        );
        r.push(run.outcome.clone());
        r.push(field(run.reason.as_deref().unwrap_or("")));
        for j in 0..n_metrics {
            match result.and_then(|r| r.metrics.get(j)) {
                Some(m) => r.extend(
                    m.values
                        .iter()
                        .map(|v| v.map(|x| x.to_string()).unwrap_or_default()),
                ),
                None => r.extend(std::iter::repeat_n(String::new(), FIELDS.len())),
            }
        }
        r.push(result.map(|r| r.wall_s.to_string()).unwrap_or_default());
        self.out
            .write_all((r.join(",") + "\n").as_bytes())
            .map_err(self.io())
    }

    fn finish(mut self) -> Result<(), StudyError> {
        self.out.flush().map_err(self.io())
    }
}

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

fn write_summary_csv(
    path: &Path,
    names: &[(String, String)],
    stats: &[Vec<Quantiles>],
    runs: usize,
) -> Result<(), StudyError> {
    let mut text = String::from("metric,unit,field,values,min,p5,p50,p95,max,failure rate\n");
    for ((signal, unit), fields) in names.iter().zip(stats) {
        for (f, q) in FIELDS.iter().zip(fields) {
            let num = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
            text += &format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                field(signal),
                field(unit),
                field(f),
                q.n,
                num(q.min),
                num(q.p5),
                num(q.p50),
                num(q.p95),
                num(q.max),
                failure_rate(q.n, runs)
            );
        }
    }
    std::fs::write(path, text).map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The share of runs without a value (the run did not finish, or never reached the figure,
/// such as a settling time).
fn failure_rate(n: usize, runs: usize) -> f64 {
    if runs == 0 {
        0.0
    } else {
        (runs - n.min(runs)) as f64 / runs as f64
    }
}

/// The [`WORST`] runs as (plan position, score): runs that did not finish first (score ∞),
/// then by the largest over the metrics of IAE / median IAE.
fn worst_runs(
    iae: &[(usize, bool, Vec<Option<f64>>)],
    stats: &[Vec<Quantiles>],
) -> Vec<(usize, f64)> {
    let medians: Vec<Option<f64>> = stats.iter().map(|f| f[IAE].p50).collect();
    let mut scored: Vec<(usize, f64)> = iae
        .iter()
        .map(|(k, finished, values)| {
            let score = if *finished {
                values
                    .iter()
                    .zip(&medians)
                    .filter_map(|(v, m)| Some(v.as_ref()? / m.filter(|m| *m > 0.0)?))
                    .fold(0.0, f64::max)
            } else {
                f64::INFINITY
            };
            (*k, score)
        })
        .collect();
    // Stable: equal scores keep plan order.
    scored.sort_by(|a, b| b.1.total_cmp(&a.1));
    scored.truncate(WORST);
    scored
}

fn write_summary_md(
    path: &Path,
    plan: &Plan,
    names: &[(String, String)],
    stats: &[Vec<Quantiles>],
    outcomes: &BTreeMap<String, usize>,
    worst: &[(usize, f64)],
    iae_of: impl Fn(usize) -> Vec<Option<f64>>,
) -> Result<(), StudyError> {
    let runs = plan.runs.len();
    let g = |x: Option<f64>| x.map_or_else(|| "–".into(), |x| format!("{x:.4}"));
    let mut md = format!(
        "# Sweep summary\n\nScenario `{}` (sha256 {}), plan {}: {runs} runs.\n\n",
        plan.scenario
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        short(&plan.scenario_sha256),
        short(&plan.plan_sha256)
    );
    md += "| outcome | runs |\n|---|---:|\n";
    for (o, n) in outcomes {
        md += &format!("| {o} | {n} |\n");
    }
    md += "\nPer metric, over the runs that have a value; the failure rate is the share of runs \
           without one (the run did not finish, or never reached that figure).\n\n";
    md += "| metric | field | min | p5 | p50 | p95 | max | failure rate |\n\
           |---|---|---:|---:|---:|---:|---:|---:|\n";
    for ((signal, unit), fields) in names.iter().zip(stats) {
        for (f, q) in FIELDS.iter().zip(fields) {
            md += &format!(
                "| {signal} [{unit}] | {f} | {} | {} | {} | {} | {} | {:.1} % |\n",
                g(q.min),
                g(q.p5),
                g(q.p50),
                g(q.p95),
                g(q.max),
                100.0 * failure_rate(q.n, runs)
            );
        }
    }
    md += "\n## The worst runs\n\nRuns that did not finish first, then by their worst IAE \
           relative to the median run's (the largest over the metrics of IAE / median IAE).\n\n\
           | run | parameters | IAE / median |";
    for (signal, _) in names {
        md += &format!(" IAE {signal} |");
    }
    md += &format!("\n|---|---|---:|{}\n", "---:|".repeat(names.len()));
    for &(k, score) in worst {
        let run = &plan.runs[k];
        let score = if score.is_finite() {
            format!("{score:.2}")
        } else {
            "did not finish".into()
        };
        md += &format!("| {} | {} | {score} |", run.id, label(&run.overrides));
        for v in iae_of(k) {
            md += &format!(" {} |", g(v));
        }
        md += "\n";
    }
    std::fs::write(path, md).map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_short_and_unambiguous() {
        let o: Overrides = [
            ("plant.gain_scale.ux".to_string(), toml::Value::Float(1e300)),
            ("plant.input_delay.ux".to_string(), toml::Value::Integer(3)),
            (
                "controller.pi_x.parameters.Kp".to_string(),
                toml::Value::Float(2.5),
            ),
        ]
        .into_iter()
        .collect();
        assert_eq!(label(&o), "gain_scale.ux=1e300 input_delay.ux=3 Kp=2.5");
        assert_eq!(label(&Overrides::default()), "nominal");
    }
}
