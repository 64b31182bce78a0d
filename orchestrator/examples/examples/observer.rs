//! Attaches an observer of your own, beside a CSV writer: it tracks the largest rail
//! deviation from the reference while the run goes, without keeping the rows.
//!
//! `cargo run -p cosim-examples --example observer`

use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, RecordingError};
use cosim_core::{Engine, Session};
use cosim_outputs::csv::CsvWriter;
use cosim_scenario::Scenario;

/// The largest |plant.x − ref.x| after the step.
#[derive(Debug, Default)]
struct PeakError {
    columns: Option<(usize, usize)>,
    peak: f64,
}

impl Observer for PeakError {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let at = |n: &str| signals.iter().position(|s| s.name == n);
        self.columns = at("plant.x").zip(at("ref.x"));
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        if let Some((x, r)) = self.columns
            && values[0] > 1.0
        {
            self.peak = self.peak.max((values[x] - values[r]).abs());
        }
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::load(cosim_examples::path("scenarios/crane_pi.toml"))?;
    let dir = std::env::temp_dir().join("cosim_observer_example");
    std::fs::create_dir_all(&dir)?;
    let mut csv = CsvWriter::new(dir.join("signals.csv"));
    let mut peak = PeakError::default();
    let mut session = Session::new(Engine::from_system(&scenario.system(), false)?);
    session.observe(&mut csv).observe(&mut peak);
    session.run(&Default::default())?;
    drop(session);
    println!(
        "peak |x − r| after 1 s: {:.4} m; CSV in {}",
        peak.peak,
        dir.display()
    );
    Ok(())
}
