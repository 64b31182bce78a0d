//! Merging shard folders into one result: `sweep.csv` (one row per run, in plan order),
//! `summary.csv` and `summary.md` (per metric: min, 5/50/95 % percentiles, max and the
//! failure rate; outcome counts; the worst runs with their parameters), `envelope.svg` (the
//! band of the measured signal over all finished runs, the nominal run on top) and, for
//! sweeps of a few runs, `sweep.svg` (every run overlaid).
//!
//! The merge reads one result at a time and streams the plan: what it holds does not grow
//! with the number of runs (see [`merge`]).

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::StudyError;
use super::execute::{FIELDS, RESULT, RunOutcome, RunResult, result_files};
use super::plan::{Overrides, Plan};
use super::stats::{Quantiles, quantiles};
use cosim_outputs::plot::{Curve, EnvelopePanel, plot_envelope, plot_overlay};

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
///
/// Memory does not grow with the number of runs: the plan is streamed (three passes), each
/// result is read, written out and dropped, and the metric values go to a spill file from
/// which the percentiles are computed one column at a time (8 bytes per run, for that
/// column only).
pub fn merge(dirs: &[PathBuf], out: &Path, allow_missing: bool) -> Result<MergeReport, StudyError> {
    let Some(first) = dirs.first() else {
        return Err(StudyError::NoShards);
    };
    let plan = shard_plan(first)?;
    let scan = scan_folders(&plan, dirs)?;
    let mut problems = scan.problems.clone();
    problems.extend(check_coverage(&plan, &scan, allow_missing)?);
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
    let names = scan.names.clone().unwrap_or_default();
    let mut csv = CsvOut::create(&csv_path, &plan.keys, &names)?;
    let mut spill = Spill::create(out, names.len())?;
    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
    // Per metric signal: the band over the finished runs and the nominal run's curve.
    let mut bands: Vec<Band> = names.iter().map(|_| Band::new(scan.t_end)).collect();
    let mut nominals: Vec<Option<Curve>> = vec![None; names.len()];
    let mut overlay: Vec<Curve> = Vec::new();
    let mut table = Vec::new();
    let small = plan.len <= OVERLAY_RUNS;
    // Pass 3 over the plan: every run's row, in plan order.
    plan.each_run(|k, run| {
        let holder = scan
            .folders
            .iter()
            .find(|d| d.join(&run.id).join(RESULT).is_file());
        let result = match holder {
            Some(d) => Some(RunResult::load(&d.join(&run.id).join(RESULT))?),
            None => None,
        };
        let outcome = result
            .as_ref()
            .map_or("not run", |r| r.outcome.name())
            .to_string();
        *outcomes.entry(outcome.clone()).or_default() += 1;
        if let Some(r) = &result {
            spill.push(k, r)?;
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
            id: run.id,
            overrides: run.overrides,
            outcome,
            reason: result.as_ref().and_then(|r| r.reason.clone()),
            first_metric: result
                .as_ref()
                .and_then(|r| r.metrics.first())
                .map(|m| (m.signal.clone(), m.values.clone())),
        };
        csv.row(&plan.keys, &merged, result.as_ref(), names.len())?;
        if small {
            table.push(merged);
        }
        Ok(())
    })?;
    csv.finish()?;

    let stats = spill.quantiles()?;
    let summary = out.join("summary.csv");
    write_summary_csv(&summary, &names, &stats, plan.len)?;
    let worst = worst_runs(&plan, &mut spill, &stats)?;
    write_summary_md(
        &out.join("summary.md"),
        &plan,
        &names,
        &stats,
        &outcomes,
        &worst,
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
        runs: plan.len,
        plan,
        outcomes,
        csv: csv_path,
        summary,
        envelope,
        table,
    })
}

/// A shard folder's plan; a folder without one is not a shard's.
fn shard_plan(dir: &Path) -> Result<Plan, StudyError> {
    Plan::load(&dir.join("plan.json")).map_err(|e| match e {
        StudyError::Read { .. } => StudyError::NotShard {
            folder: dir.to_path_buf(),
        },
        e => e,
    })
}

/// What pass 1 learns from the folders' results.
#[derive(Debug, Default)]
struct Scan {
    /// The folders of this plan, each once.
    folders: Vec<PathBuf>,
    problems: Vec<String>,
    /// The shards (`I/N`) the results were made by.
    shards: BTreeSet<String>,
    /// Results of this plan found.
    results: usize,
    t_end: f64,
    /// The metric entries (signal, unit), from the first result that has them: the scenario
    /// gives every run the same.
    names: Option<Vec<(String, String)>>,
}

/// Pass 1 over the folders: which hold this plan, and every result of another plan, named.
fn scan_folders(plan: &Plan, dirs: &[PathBuf]) -> Result<Scan, StudyError> {
    let mut scan = Scan::default();
    let mut seen = BTreeSet::new();
    for dir in dirs {
        if !seen.insert(std::path::absolute(dir).unwrap_or_else(|_| dir.clone())) {
            continue;
        }
        if shard_plan(dir)?.plan_sha256 != plan.plan_sha256 {
            scan.problems.push(format!(
                "'{}' holds the runs of another plan than '{}'",
                dir.display(),
                scan.folders
                    .first()
                    .map_or_else(|| "the first folder".into(), |f| f.display().to_string())
            ));
            continue;
        }
        scan.folders.push(dir.clone());
        for file in result_files(dir)? {
            let file = file?;
            let r = RunResult::load(&file)?;
            if r.plan_sha256 != plan.plan_sha256 {
                scan.problems.push(format!(
                    "foreign run '{}' (of plan {})",
                    file.display(),
                    short(&r.plan_sha256)
                ));
                continue;
            }
            scan.results += 1;
            for c in &r.curves {
                scan.t_end = c.t.iter().map(|&t| f64::from(t)).fold(scan.t_end, f64::max);
            }
            if !scan.shards.contains(&r.shard) {
                scan.shards.insert(r.shard.clone());
            }
            if scan.names.is_none() && !r.metrics.is_empty() {
                scan.names = Some(
                    r.metrics
                        .iter()
                        .map(|m| (m.signal.clone(), m.unit.clone()))
                        .collect(),
                );
            }
        }
    }
    // Directory order is the filesystem's: sort, so the message is the same everywhere.
    scan.problems.sort();
    Ok(scan)
}

/// Problems named in full; beyond these, a count.
const NAMED: usize = 5;

/// What keeps shards from merging, one message each; joined into [`StudyError::Merge`].
type Problems = Vec<String>;

/// Pass 2 over the plan: every run's result is in exactly one folder, and every result of
/// this plan is one of its runs.
fn check_coverage(plan: &Plan, scan: &Scan, allow_missing: bool) -> Result<Problems, StudyError> {
    // The shard count the results were made with, when they agree on one.
    let counts: BTreeSet<usize> = scan
        .shards
        .iter()
        .filter_map(|s| s.split_once('/').and_then(|(_, n)| n.parse().ok()))
        .collect();
    let shard_count = (counts.len() == 1)
        .then(|| counts.first().copied())
        .flatten();
    let mut missing = Named::default();
    let mut twice = Named::default();
    let mut lacking: BTreeSet<usize> = BTreeSet::new();
    let mut matched = 0;
    plan.each_run(|k, run| {
        let holders: Vec<&PathBuf> = scan
            .folders
            .iter()
            .filter(|d| d.join(&run.id).join(RESULT).is_file())
            .collect();
        matched += holders.len();
        match holders.as_slice() {
            [] => {
                missing.add(run.id);
                if let Some(n) = shard_count {
                    lacking.insert(k % n);
                }
            }
            [_] => {}
            [a, b, ..] => twice.add(format!(
                "run '{}' twice: '{}' and '{}'",
                run.id,
                a.join(&run.id).display(),
                b.join(&run.id).display()
            )),
        }
        Ok(())
    })?;
    let mut problems = Vec::new();
    if twice.count > 0 {
        problems.push(twice.text("; "));
    }
    if missing.count > 0 && !allow_missing {
        let hint = match (shard_count, lacking.first()) {
            (Some(n), Some(first)) => {
                let list: Vec<String> = lacking.iter().map(|i| format!("{i}/{n}")).collect();
                format!(
                    " (from shard {}): run it again, e.g. `cosim sweep run PLAN --shard \
                     {first}/{n} --out DIR`, and merge its folder too",
                    list.join(", ")
                )
            }
            _ => ": run the shards that hold them, and merge all their folders".into(),
        };
        problems.push(format!(
            "{} of {} runs have no result: {}{hint}",
            missing.count,
            plan.len,
            missing.text(", ")
        ));
    }
    if scan.results > matched {
        problems.push(format!(
            "{} results carry this plan's hash but lie in no run's folder (a run folder was \
             renamed or moved): put each back under its run's id",
            scan.results - matched
        ));
    }
    Ok(problems)
}

/// The first [`NAMED`] of a list of problems, and how many there are.
#[derive(Debug, Default)]
struct Named {
    shown: Vec<String>,
    count: usize,
}

impl Named {
    fn add(&mut self, item: String) {
        if self.shown.len() < NAMED {
            self.shown.push(item);
        }
        self.count += 1;
    }

    fn text(&self, separator: &str) -> String {
        let more = self.count - self.shown.len();
        let more = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        self.shown.join(separator) + &more
    }
}

/// The runs' metric values on disk, one record per run that has a result: its plan position,
/// whether it finished, and each metric's [`FIELDS`] (NaN where missing), as f64.
struct Spill {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    metrics: usize,
}

impl Spill {
    fn create(dir: &Path, metrics: usize) -> Result<Self, StudyError> {
        let io = |source| StudyError::Write {
            path: dir.to_path_buf(),
            source,
        };
        Ok(Self {
            file: std::io::BufWriter::new(tempfile::tempfile_in(dir).map_err(io)?),
            path: dir.to_path_buf(),
            metrics,
        })
    }

    fn io(&self) -> impl Fn(std::io::Error) -> StudyError + '_ {
        |source| StudyError::Write {
            path: self.path.clone(),
            source,
        }
    }

    fn record_len(&self) -> usize {
        2 + self.metrics * FIELDS.len()
    }

    fn push(&mut self, k: usize, r: &RunResult) -> Result<(), StudyError> {
        let mut record = vec![f64::NAN; self.record_len()];
        record[0] = k as f64;
        record[1] = f64::from(u8::from(r.outcome == RunOutcome::Finished));
        for (j, m) in r.metrics.iter().enumerate().take(self.metrics) {
            for (f, v) in m.values.iter().enumerate().take(FIELDS.len()) {
                record[2 + j * FIELDS.len() + f] = v.unwrap_or(f64::NAN);
            }
        }
        let bytes: Vec<u8> = record.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.file.write_all(&bytes).map_err(self.io())
    }

    /// Calls `f` with each record, in the order they were pushed.
    fn each(&mut self, mut f: impl FnMut(&[f64])) -> Result<(), StudyError> {
        use std::io::Seek as _;
        self.file.flush().map_err(self.io())?;
        let path = self.path.clone();
        let len = self.record_len();
        let io = |source| StudyError::Read {
            path: path.clone(),
            source,
        };
        let file = self.file.get_mut();
        file.rewind().map_err(io)?;
        cosim_outputs::spill::each_record(&*file, len, &mut f).map_err(io)?;
        // Further pushes append.
        file.seek(std::io::SeekFrom::End(0)).map_err(io)?;
        Ok(())
    }

    /// [metric][field] quantiles, one column in memory at a time.
    fn quantiles(&mut self) -> Result<Vec<Vec<Quantiles>>, StudyError> {
        let mut stats = vec![Vec::new(); self.metrics];
        for (j, fields) in stats.iter_mut().enumerate() {
            for f in 0..FIELDS.len() {
                let mut column = Vec::new();
                self.each(|r| {
                    let x = r[2 + j * FIELDS.len() + f];
                    if !x.is_nan() {
                        column.push(x);
                    }
                })?;
                fields.push(quantiles(&mut column));
            }
        }
        Ok(stats)
    }
}

/// A row of the worst-runs table.
#[derive(Debug, Clone)]
struct Worst {
    k: usize,
    score: f64,
    iae: Vec<Option<f64>>,
    id: String,
    label: String,
}

/// The [`WORST`] runs: runs that did not finish first (score ∞), then by the largest over
/// the metrics of IAE / median IAE; equal scores in plan order.
fn worst_runs(
    plan: &Plan,
    spill: &mut Spill,
    stats: &[Vec<Quantiles>],
) -> Result<Vec<Worst>, StudyError> {
    let medians: Vec<Option<f64>> = stats.iter().map(|f| f[IAE].p50).collect();
    let mut worst: Vec<Worst> = Vec::new();
    spill.each(|r| {
        let iae: Vec<Option<f64>> = (0..medians.len())
            .map(|j| Some(r[2 + j * FIELDS.len() + IAE]).filter(|x| !x.is_nan()))
            .collect();
        let score = if r[1] > 0.5 {
            iae.iter()
                .zip(&medians)
                .filter_map(|(v, m)| Some(v.as_ref()? / m.filter(|m| *m > 0.0)?))
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        worst.push(Worst {
            k: r[0] as usize,
            score,
            iae,
            id: String::new(),
            label: String::new(),
        });
        worst.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.k.cmp(&b.k)));
        worst.truncate(WORST);
    })?;
    if !worst.is_empty() {
        plan.each_run(|k, run| {
            if let Some(w) = worst.iter_mut().find(|w| w.k == k) {
                w.label = label(&run.overrides);
                w.id = run.id;
            }
            Ok(())
        })?;
    }
    Ok(worst)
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
        let mut r = vec![field(&run.id)];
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

fn write_summary_md(
    path: &Path,
    plan: &Plan,
    names: &[(String, String)],
    stats: &[Vec<Quantiles>],
    outcomes: &BTreeMap<String, usize>,
    worst: &[Worst],
) -> Result<(), StudyError> {
    let runs = plan.len;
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
    for w in worst {
        let score = if w.score.is_finite() {
            format!("{:.2}", w.score)
        } else {
            "did not finish".into()
        };
        md += &format!("| {} | {} | {score} |", w.id, w.label);
        for &v in &w.iae {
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
