#!/usr/bin/env bash
# The main demo: sets everything up, builds the controller FMUs and `cosim`, and runs the
# optimal PI controller of paper 002 against the MuJoCo model of the Inteco 3D crane.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash scripts/setup-mujoco.sh
echo "demo: building the controller FMUs (target/fmu/*.fmu) and cosim ..." >&2
cargo fmu
cargo build --release --quiet -p orchestrator --bin cosim
./target/release/cosim run scenarios/crane_pi.toml --out results/crane_pi "$@"
echo "demo: done. Open results/crane_pi/plot.svg for the plot; signals.csv and run.json hold the data."
