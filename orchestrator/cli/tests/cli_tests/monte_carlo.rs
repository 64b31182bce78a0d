//! `docs/monte-carlo.md` and its studies' files cannot go stale unnoticed. Regenerating them
//! (`cosim reproduce --monte-carlo`) is 600 runs, too many for the test suite; the test checks
//! what the page follows from instead, in full where that is cheap:
//!
//! - the page equals the one rendered from the committed `runs.csv` tables (every count,
//!   share and conclusion on it comes from them);
//! - each study's plan, made from today's scenario and design, lists the committed table's
//!   runs with their parameters, and the committed `summary.md` is that plan's;
//! - every tenth run of each plan (shard 0/10), rerun, gives the committed row: the outcome
//!   exactly, the figures to 1e-9 relative (last-bit differences of another CPU's libm stay
//!   below it; a changed model moves them by a communication step, 1e-3 s, or more).
#![allow(clippy::unwrap_used)]

use std::path::Path;

use cosim_cli::monte_carlo::runs::{RUNS, Row, Table};
use cosim_cli::monte_carlo::studies::STUDIES;
use cosim_cli::monte_carlo::{folder_of, render_committed, rerun_shard};
use cosim_study::shard::Shard;

const STALE: &str = "docs/monte-carlo.md or docs/monte-carlo/ is stale: run `cosim reproduce \
                     --monte-carlo` from the repository root (after `cargo fmu`)";

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
}

fn first_difference(committed: &str, fresh: &str) -> String {
    let (a, b): (Vec<&str>, Vec<&str>) = (committed.lines().collect(), fresh.lines().collect());
    let line = (0..a.len().max(b.len()))
        .find(|&i| a.get(i) != b.get(i))
        .unwrap_or(a.len());
    let show = |v: &[&str]| v.get(line).copied().unwrap_or("<end of file>").to_owned();
    format!(
        "first difference at line {}:\n  committed:   {}\n  regenerated: {}",
        line + 1,
        show(&a),
        show(&b)
    )
}

#[test]
fn committed_monte_carlo_page_follows_from_its_tables() {
    let page = repo().join("docs/monte-carlo.md");
    let fresh =
        render_committed(repo(), &folder_of(&page)).unwrap_or_else(|e| panic!("{STALE}: {e:#}"));
    let committed = std::fs::read_to_string(&page).unwrap();
    assert!(
        committed == fresh,
        "{STALE}\n{}",
        first_difference(&committed, &fresh)
    );
}

fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * a.abs().max(1.0),
        (a, b) => a.is_none() && b.is_none(),
    }
}

fn same_run(committed: &Row, fresh: &Row) -> bool {
    committed.id == fresh.id
        && committed.outcome == fresh.outcome
        && committed.values == fresh.values
        && committed.figures.len() == fresh.figures.len()
        && committed
            .figures
            .iter()
            .flatten()
            .zip(fresh.figures.iter().flatten())
            .all(|(a, b)| close(*a, *b))
}

#[test]
fn committed_monte_carlo_runs_are_what_the_studies_give_today() {
    let folder = repo().join("docs/monte-carlo");
    let dir = tempfile::tempdir().unwrap();
    let shard = Shard {
        index: 0,
        count: 10,
    };
    for study in STUDIES {
        let committed = Table::read(&folder.join(study.name).join(RUNS)).unwrap();
        let (plan, fresh) = rerun_shard(repo(), &study, shard, &dir.path().join(study.name), 2)
            .unwrap_or_else(|e| panic!("{}: {e:#}", study.name));

        // The plan's runs and parameters, every one of them.
        let mut planned = Vec::new();
        plan.each_run(|_, run| {
            planned.push(run.id);
            Ok(())
        })
        .unwrap();
        let ids: Vec<String> = committed.rows.iter().map(|r| r.id.clone()).collect();
        assert_eq!(ids, planned, "{STALE}: {} plans other runs", study.name);
        assert_eq!(
            committed.keys, plan.keys,
            "{STALE}: {} varies other keys",
            study.name
        );
        let summary = std::fs::read_to_string(folder.join(study.name).join("summary.md")).unwrap();
        assert!(
            summary.contains(&format!("plan {}:", &plan.plan_sha256[..12])),
            "{STALE}: {}/summary.md is not of plan {}",
            study.name,
            &plan.plan_sha256[..12]
        );

        // A tenth of the runs, rerun.
        assert_eq!(
            fresh.rows.len(),
            plan.len.div_ceil(10),
            "{}: the shard's runs",
            study.name
        );
        assert_eq!(fresh.signals, committed.signals, "{STALE}: {}", study.name);
        for row in &fresh.rows {
            let old = committed.rows.iter().find(|r| r.id == row.id).unwrap();
            assert!(
                same_run(old, row),
                "{STALE}: {} {} differs:\n  committed:   {old:?}\n  regenerated: {row:?}",
                study.name,
                row.id
            );
        }
    }
}
