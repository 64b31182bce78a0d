#!/usr/bin/env bash
# The whole test suite: set-up (MuJoCo library, Debian packages, Python venv with pinned test
# tools), the FMUs and `cosim`, then the Rust tests, the doctests, the C API under valgrind and
# the Python cross-checks. Prints how long each stage took.
#
# Everything is built in one cargo profile, release (COSIM_TEST_PROFILE overrides it): the
# profile `cargo fmu` and scripts/demo.sh build in, so the dependencies are compiled once for the
# FMUs, the demo, the tests and the Python checks, and the tests that run co-simulations, the
# papers' designs and the memory checks run optimised.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
profile=${COSIM_TEST_PROFILE:-release}
export COSIM_TEST_PROFILE=$profile
# The set-up below installs every tool the tests use, so a test that would skip for a missing
# tool fails instead (tests/support/required_tools.rs, tests/python/conftest.py).
export COSIM_REQUIRE_TOOLS=1
# `cargo build --profile dev` puts its output in target/debug.
out_dir=$profile
[[ $profile == dev ]] && out_dir=debug
target=${CARGO_TARGET_DIR:-$root/target}
stage() { echo "test: $1 ($(( SECONDS - stage_start )) s)" >&2; stage_start=$SECONDS; }
stage_start=$SECONDS
bash scripts/setup-mujoco.sh
# The Debian packages and the Python venv install while cargo compiles (they wait on the
# network and the disk, the build on the CPU); the tests start once both are done.
setup_log=$(mktemp)
{ bash scripts/setup-system.sh && bash scripts/setup-python.sh; } >"$setup_log" 2>&1 &
setup_pid=$!
cargo fmu
stage "FMUs built (target/fmu)"
# Builds every test binary, and target/$out_dir/cosim and the examples, which the Python tests
# drive.
nextest=0
cargo nextest --version >/dev/null 2>&1 && nextest=1
if (( nextest )); then
  cargo nextest run --workspace --cargo-profile "$profile" --no-run
else
  cargo test --workspace --profile "$profile" --no-run --quiet
fi
stage "tests built"
status=0
wait "$setup_pid" || status=$?
cat "$setup_log" >&2
rm -f "$setup_log"
(( status == 0 )) || { echo "test: the set-up failed (above)" >&2; exit "$status"; }
stage "set-up done (Debian packages, Python venv)"
# The closing line counts the tests.
if (( nextest )); then
  cargo nextest run --workspace --cargo-profile "$profile" --no-fail-fast \
    --status-level fail --final-status-level slow
else
  echo "test: cargo-nextest is not installed; running cargo test" >&2
  log=$(mktemp)
  cargo test --workspace --profile "$profile" --quiet 2>&1 | tee "$log"
  awk '/^test result:/ { for (i = 1; i <= NF; i++) if ($(i+1) ~ /^(passed|failed|ignored);?$/) n[$(i+1)] += $i }
       END { printf "Summary: %d tests run: %d passed, %d failed, %d ignored\n",
             n["passed;"] + n["failed;"], n["passed;"], n["failed;"], n["ignored;"] }' "$log"
  rm -f "$log"
fi
stage "Rust tests passed"
cargo test --workspace --profile "$profile" --doc --quiet
stage "doctests passed"
COSIM_MEMCHECK_NO_BUILD=1 bash scripts/memcheck.sh
stage "C API clean under valgrind memcheck (fuzz, state machine, behaviour, limits, sources)"
# Two workers (pytest-xdist); tests/python/conftest.py gives each worker its own ports.
COSIM_BIN="$target/$out_dir/cosim" .venv/bin/python -m pytest -q -n 2 tests/python
stage "Python cross-checks passed (FMPy, libcosimpy, fmutool, xmllint, python-control, MuJoCo, eclipse-zenoh)"
