#!/usr/bin/env bash
# The main demo: sets everything up, builds the FMUs and `cosim`, and runs the optimal PI
# controller of paper 002 against the MuJoCo model of the Inteco 3D crane.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash scripts/setup-mujoco.sh
echo "demo: building the controller and plant FMUs (target/fmu/*.fmu) and cosim;" >&2
echo "demo: the first build compiles the workspace in release mode (a few minutes on 2 cores)," >&2
echo "demo: later runs take seconds. Cargo shows its progress below." >&2
# `cosim` without its `zenoh` feature: zenoh's ~150 crates are most of a fresh build's time, and
# the demo does not publish telemetry (it says so when it runs). `cargo build --release -p cosim`
# builds the whole command, with `cosim watch` and the run's telemetry.
cargo build --release -p fmu-build -p controller-fmu -p plant-fmu -p cosim --no-default-features
cargo fmu
cargo build --release --quiet -p cosim --bin cosim --no-default-features
./target/release/cosim run scenarios/crane_pi.toml --out results/crane_pi "$@"
echo "demo: done. Open results/crane_pi/plot.svg for the plot; signals.csv and run.json hold the data."
