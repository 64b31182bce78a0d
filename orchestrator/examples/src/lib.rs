//! Small programs, one per feature of the orchestrator's library API (`examples/`): run a
//! scenario, build a system in code, step and set values by name, snapshot and restore, attach
//! an observer. Run one from the repository root after `cargo fmu`:
//! `cargo run -p cosim-examples --example step_and_set`. The helpers here find the repository's
//! scenarios, models and built FMUs from any working directory.

use std::path::{Path, PathBuf};

use cosim_scenario::{SystemBuilder, Waveform};

/// The repository root (two folders above this crate).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap_or_else(|_| PathBuf::from("."))
}

/// A file of the repository, by its path from the root.
pub fn path(relative: &str) -> PathBuf {
    repo().join(relative)
}

/// `scenarios/crane_pi.toml` written in code: paper 002's optimal PI on the crane's rail, a
/// 0.27 m reference step at 0.5 s and a 0.3 input disturbance from 5 s. The tests check that
/// it is the TOML scenario's system, row for row.
pub fn crane_pi() -> SystemBuilder {
    SystemBuilder::new("crane_pi", 10.0, 0.01)
        .plant(path("models/crane3d.xml"))
        .fmu("pi_x", path("target/fmu/pi.fmu"))
        .parameter("pi_x", "Kp", 25.32)
        .parameter("pi_x", "Ki", 31.1)
        .parameter("pi_x", "limit", true)
        .reference(
            "x",
            "m",
            Waveform::Step {
                time: 0.5,
                initial: 0.0,
                final_value: 0.27,
            },
        )
        .connect("ref.x", "pi_x.r")
        .connect("plant.x", "pi_x.y")
        .connect("pi_x.u", "plant.ux")
        .disturbance(
            "plant.ux",
            Waveform::Step {
                time: 5.0,
                initial: 0.0,
                final_value: 0.3,
            },
        )
}
