#!/usr/bin/env bash
# The whole test suite: set-up (MuJoCo library, Debian packages, Python venv with pinned test
# tools), the FMUs and `cosim`, then the Rust tests and the Python cross-checks. Prints how long
# each stage took.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
stage() { echo "test: $1 ($(( SECONDS - stage_start )) s)" >&2; stage_start=$SECONDS; }
stage_start=$SECONDS
bash scripts/setup-mujoco.sh
bash scripts/setup-system.sh
bash scripts/setup-python.sh
stage "set-up done"
cargo fmu
stage "FMUs built (target/fmu)"
# Also builds target/debug/cosim, which the Python tests drive.
cargo test --workspace --quiet
stage "Rust tests passed"
bash scripts/memcheck.sh
stage "C API clean under valgrind memcheck (fuzz, state machine, behaviour, limits)"
.venv/bin/python -m pytest -q tests/python
stage "Python cross-checks passed (FMPy, libcosimpy, fmutool, xmllint, python-control, MuJoCo, eclipse-zenoh)"
