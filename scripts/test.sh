#!/usr/bin/env bash
# The whole test suite: set-up (MuJoCo library, Debian packages, Python venv with pinned test
# tools), the FMUs and `cosim`, then the Rust tests and the Python cross-checks.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash scripts/setup-mujoco.sh
bash scripts/setup-system.sh
bash scripts/setup-python.sh
echo "test: building the FMUs ..." >&2
cargo fmu
echo "test: Rust tests ..." >&2
# Also builds target/debug/cosim, which the Python tests drive.
cargo test --workspace --quiet
echo "test: Python cross-checks (FMPy, libcosimpy, fmutool, MuJoCo Python, eclipse-zenoh) ..." >&2
.venv/bin/python -m pytest -q tests/python
