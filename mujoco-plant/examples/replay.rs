//! Steps a model through the plant API with inputs read from a CSV file and writes the
//! trajectory, for bit-for-bit cross-checks by other tools (tests/python/test_plant_fmu_physics.py
//! feeds the same inputs to the plant FMU through FMPy).
//!
//! Usage: `cargo run -p mujoco-plant --example replay -- MODEL.xml INPUTS.csv OUT.csv`
//!
//! INPUTS.csv: a header naming some of the model's inputs (the others stay 0), then one row per
//! communication step: row k is held over step k (from t = k h to (k + 1) h), at the model's
//! default communication step. Values are parsed exactly (Rust's `f64` parser rounds
//! correctly, so Python's `repr` round-trips).
//!
//! OUT.csv: as the `trajectory` example: columns time, every input (the values held during the
//! step that ends at that time), every output; row 0 is the initial state with the inputs at 0.
//! Every number is printed in Rust's shortest round-trip form.

use std::error::Error;

use mujoco_plant::Plant;

#[path = "common/trajectory_csv.rs"]
mod trajectory_csv;
use trajectory_csv::TrajectoryCsv;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, model, inputs, out] = args.as_slice() else {
        return Err("usage: replay MODEL.xml INPUTS.csv OUT.csv".into());
    };
    let mut plant = Plant::builder(model).build()?;
    let text = std::fs::read_to_string(inputs).map_err(|e| format!("{inputs}: {e}"))?;
    let mut lines = text.lines();
    let columns: Vec<usize> = lines
        .next()
        .ok_or_else(|| format!("{inputs}: empty"))?
        .split(',')
        .map(|name| plant.input_index(name.trim()))
        .collect::<Result<_, _>>()?;
    let mut csv = TrajectoryCsv::create(out, &plant)?;
    let mut u = vec![0.0; plant.inputs().len()];
    csv.row(&plant, &u)?;
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{inputs}: row {}: {e}", k + 1))?;
        if values.len() != columns.len() {
            return Err(format!("{inputs}: row {} has {} values", k + 1, values.len()).into());
        }
        for (&i, &v) in columns.iter().zip(&values) {
            u[i] = v;
            plant.set_input(i, v);
        }
        plant.step()?;
        csv.row(&plant, &u)?;
    }
    Ok(())
}
