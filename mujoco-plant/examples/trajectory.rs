//! Writes a trajectory of a model through the plant API as CSV, for cross-checks by other
//! tools (tests/python/test_plant_mujoco_python.py replays it with the Python `mujoco` package).
//!
//! Usage: `cargo run -p mujoco-plant --example trajectory -- MODEL.xml STEPS OUT.csv`
//!
//! Input i at step k (time t = k h) is the deterministic excitation
//!   u_i = c_i + 0.8 r_i sin(2π (0.7 + 0.9 i) t + i),
//! with c_i, r_i the centre and half-width of the actuator's ctrlrange (1 and 0 without one),
//! so both sides can compute it. Columns: time, the inputs applied during the step that ends at
//! that time, then every output; row 0 is the initial state with the inputs at 0.

use std::error::Error;

use mujoco_plant::Plant;

#[path = "common/trajectory_csv.rs"]
mod trajectory_csv;
use trajectory_csv::TrajectoryCsv;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, model, steps, out] = args.as_slice() else {
        return Err("usage: trajectory MODEL.xml STEPS OUT.csv".into());
    };
    let steps: usize = steps.parse()?;
    let mut plant = Plant::builder(model).build()?;
    let ranges: Vec<(f64, f64)> = (0..plant.inputs().len())
        .map(|i| {
            let limited = plant.model().actuator_ctrllimited()[i];
            let [lo, hi] = plant.model().actuator_ctrlrange()[i];
            if limited {
                (0.5 * (lo + hi), 0.5 * (hi - lo))
            } else {
                (0.0, 1.0)
            }
        })
        .collect();
    let mut csv = TrajectoryCsv::create(out, &plant)?;
    csv.row(&plant, &vec![0.0; ranges.len()])?;
    let h = plant.comm_step();
    for k in 0..steps {
        let t = k as f64 * h;
        let u: Vec<f64> = ranges
            .iter()
            .enumerate()
            .map(|(i, &(c, r))| {
                let f = 0.7 + 0.9 * i as f64;
                c + 0.8 * r * (2.0 * std::f64::consts::PI * f * t + i as f64).sin()
            })
            .collect();
        for (i, &v) in u.iter().enumerate() {
            plant.set_input(i, v);
        }
        plant.step()?;
        csv.row(&plant, &u)?;
    }
    Ok(())
}
