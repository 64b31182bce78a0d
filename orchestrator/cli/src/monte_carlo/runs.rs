//! `runs.csv`: one row per run of a study, with the figures `docs/monte-carlo.md` counts (the
//! parameters, the outcome and, per measured signal, its final value, overshoot, settling
//! time and range). The page is rendered from these tables alone, so the committed tables are
//! what a reader can check it against, and what the staleness test reruns a part of.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, bail};
use cosim_study::execute::{FIELDS, RESULT, RunResult};
use cosim_study::plan::Plan;

/// The file name of a study's table.
pub const RUNS: &str = "runs.csv";

/// What a row holds of each measured signal, in the table's column order.
pub const FIGURES: [&str; 5] = ["final", "overshoot [%]", "settling [s]", "min", "max"];

/// One run: its varied values (in the plan's key order; the nominal run has only the grid's),
/// outcome and figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub id: String,
    pub values: Vec<Option<f64>>,
    pub outcome: String,
    /// Per measured signal, [`FIGURES`]; `None` where the run has no such figure.
    pub figures: Vec<[Option<f64>; 5]>,
}

impl Row {
    /// The figure `name` (one of [`FIGURES`]) of the signal at `signal`.
    pub fn figure(&self, signal: usize, name: &str) -> Option<f64> {
        let f = FIGURES.iter().position(|n| *n == name)?;
        self.figures.get(signal).and_then(|s| s[f])
    }

    pub fn is_nominal(&self) -> bool {
        self.id.starts_with("nominal")
    }

    fn of(plan: &Plan, result: &RunResult) -> anyhow::Result<Self> {
        let values = plan
            .keys
            .iter()
            .map(|k| {
                result
                    .overrides
                    .get(k)
                    .map(|v| {
                        v.as_float()
                            .or_else(|| v.as_integer().map(|i| i as f64))
                            .with_context(|| {
                                format!("run {}: {k} = {v} is not a number", result.id)
                            })
                    })
                    .transpose()
            })
            .collect::<anyhow::Result<_>>()?;
        let field = |m: &cosim_study::execute::MetricRow, name: &str| {
            FIELDS
                .iter()
                .position(|f| *f == name)
                .and_then(|i| m.values.get(i).copied().flatten())
        };
        let figures = result
            .metrics
            .iter()
            .zip(&result.curves)
            .map(|(m, c)| {
                let range = |f: fn(f32, f32) -> f32| c.y.iter().copied().reduce(f).map(f64::from);
                [
                    field(m, "final"),
                    field(m, "overshoot [%]"),
                    field(m, "settling [s]"),
                    range(f32::min),
                    range(f32::max),
                ]
            })
            .collect();
        Ok(Self {
            id: result.id.clone(),
            values,
            outcome: result.outcome.name().to_owned(),
            figures,
        })
    }
}

/// A study's runs, in plan order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub keys: Vec<String>,
    /// The measured signals (`[[metrics]]` entries), in their order.
    pub signals: Vec<String>,
    pub rows: Vec<Row>,
}

impl Table {
    /// The runs of `plan` whose results are in the sweep folder `dir` (all of them after a full
    /// sweep, one shard's after `cosim sweep run --shard`), in plan order.
    pub fn collect(plan: &Plan, dir: &Path) -> anyhow::Result<Self> {
        let mut rows = Vec::new();
        let mut signals = None;
        plan.each_run(|_, run| {
            let file = dir.join(&run.id).join(RESULT);
            if file.is_file() {
                let result = RunResult::load(&file)?;
                signals.get_or_insert_with(|| {
                    result.metrics.iter().map(|m| m.signal.clone()).collect()
                });
                rows.push(result);
            }
            Ok(())
        })?;
        let rows = rows
            .iter()
            .map(|r| Row::of(plan, r))
            .collect::<anyhow::Result<_>>()?;
        Ok(Self {
            keys: plan.keys.clone(),
            signals: signals.unwrap_or_default(),
            rows,
        })
    }

    /// The signal's position among the table's measured signals.
    pub fn signal(&self, name: &str) -> anyhow::Result<usize> {
        self.signals
            .iter()
            .position(|s| s == name)
            .with_context(|| format!("no measured signal {name} in {:?}", self.signals))
    }

    /// The key's position among the table's varied keys.
    pub fn key(&self, name: &str) -> anyhow::Result<usize> {
        self.keys
            .iter()
            .position(|s| s == name)
            .with_context(|| format!("no varied key {name} in {:?}", self.keys))
    }

    /// The perturbed runs (not the nominal one).
    pub fn perturbed(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| !r.is_nominal())
    }

    /// The table as CSV; numbers are written so that they read back to the same bits.
    pub fn to_csv(&self) -> String {
        let mut head: Vec<String> = vec!["id".into()];
        head.extend(self.keys.iter().cloned());
        head.push("outcome".into());
        for s in &self.signals {
            head.extend(FIGURES.iter().map(|f| format!("{s} {f}")));
        }
        let mut csv = head.join(",") + "\n";
        for r in &self.rows {
            let mut cells = vec![r.id.clone()];
            cells.extend(
                r.values
                    .iter()
                    .map(|v| v.map_or_else(String::new, |v| format!("{v:?}"))),
            );
            cells.push(r.outcome.clone());
            for f in r.figures.iter().flatten() {
                cells.push(f.map_or_else(String::new, |v| format!("{v:?}")));
            }
            let _ = writeln!(csv, "{}", cells.join(","));
        }
        csv
    }

    /// Reads a table written by [`to_csv`](Self::to_csv).
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read '{}'", path.display()))?;
        Self::parse(&text).with_context(|| format!("'{}'", path.display()))
    }

    fn parse(text: &str) -> anyhow::Result<Self> {
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().context("no header")?.split(',').collect();
        let outcome = head
            .iter()
            .position(|h| *h == "outcome")
            .context("no outcome column")?;
        let keys: Vec<String> = head[1..outcome].iter().map(|s| (*s).to_owned()).collect();
        let figure_columns = &head[outcome + 1..];
        if !figure_columns.len().is_multiple_of(FIGURES.len()) {
            bail!("{} figure columns", figure_columns.len());
        }
        let suffix = format!(" {}", FIGURES[0]);
        let signals = figure_columns
            .chunks(FIGURES.len())
            .map(|c| {
                c[0].strip_suffix(&suffix)
                    .map(str::to_owned)
                    .with_context(|| format!("column {} is not a signal's {}", c[0], FIGURES[0]))
            })
            .collect::<anyhow::Result<_>>()?;
        let rows = lines
            .enumerate()
            .map(|(i, l)| {
                parse_row(l, outcome, head.len()).with_context(|| format!("line {}", i + 2))
            })
            .collect::<anyhow::Result<_>>()?;
        Ok(Self {
            keys,
            signals,
            rows,
        })
    }
}

fn parse_row(line: &str, outcome: usize, columns: usize) -> anyhow::Result<Row> {
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != columns {
        bail!("{} cells, the header has {columns}", cells.len());
    }
    let number = |c: &str| -> anyhow::Result<Option<f64>> {
        if c.is_empty() {
            Ok(None)
        } else {
            Ok(Some(
                c.parse()
                    .with_context(|| format!("'{c}' is not a number"))?,
            ))
        }
    };
    let values = cells[1..outcome]
        .iter()
        .map(|c| number(c))
        .collect::<anyhow::Result<_>>()?;
    let figures = cells[outcome + 1..]
        .chunks(FIGURES.len())
        .map(|c| {
            let mut f = [None; 5];
            for (slot, cell) in f.iter_mut().zip(c) {
                *slot = number(cell)?;
            }
            Ok(f)
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(Row {
        id: cells[0].to_owned(),
        values,
        outcome: cells[outcome].to_owned(),
        figures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_reads_back_to_the_same_bits() {
        let table = Table {
            keys: vec!["plant.gain_scale.ux".into(), "plant.input_delay.ux".into()],
            signals: vec!["plant.x".into()],
            rows: vec![Row {
                id: "run-0".into(),
                values: vec![Some(0.1 + 0.2), None],
                outcome: "finished".into(),
                figures: vec![[
                    Some(1.0 / 3.0),
                    Some(-0.0),
                    None,
                    Some(f64::MIN_POSITIVE),
                    Some(1e300),
                ]],
            }],
        };
        let back = Table::parse(&table.to_csv()).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(back, table);
    }
}
