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
# The venv gets its pinned tools now and the Python package `cosim` (python/) after the build,
# whose artifacts its own build reuses.
{ bash scripts/setup-system.sh && bash scripts/setup-python.sh --tools-only; } >"$setup_log" 2>&1 &
setup_pid=$!
cargo fmu --fmi all
stage "FMUs built (target/fmu)"
# Builds every test binary, target/$out_dir/cosim and the examples, which the Python tests
# drive, and the benchmarks (built, so they cannot rot, and linted under CI's clippy wrapper;
# they are not run here): one cargo build, so the bench binaries fill the cores while the last
# test binaries link.
nextest=0
cargo nextest --version >/dev/null 2>&1 && nextest=1
# `cargo test --no-run`, not `cargo nextest run --no-run`: nextest lists the tests of every
# binary it builds, and listing runs a bench binary (harness = false) whole. The second build
# adds the examples, as programs (`--examples` would build them as tests): with it, every unit
# the test runs below ask cargo for is built, so they start at once.
cargo test --workspace --profile "$profile" --no-run --quiet --lib --bins --tests --benches
cargo test --workspace --profile "$profile" --no-run --quiet
stage "tests and benchmarks built"
# `cosim` without Zenoh, as scripts/demo.sh builds it, into target/lean/ (its own artifact
# folder, so target/$out_dir/cosim stays the whole command), on the dependencies built above:
# tests/python/test_lean_cosim.py checks it.
CARGO_BUILD_BUILD_DIR=$target CARGO_TARGET_DIR=$target/lean \
  cargo build --profile "$profile" --quiet -p cosim --bin cosim --no-default-features
stage "cosim without Zenoh built (target/lean)"
status=0
wait "$setup_pid" || status=$?
cat "$setup_log" >&2
rm -f "$setup_log"
(( status == 0 )) || { echo "test: the set-up failed (above)" >&2; exit "$status"; }
stage "set-up done (Debian packages, Python venv)"
bash scripts/setup-python.sh
stage "Python package cosim installed into .venv"
# The Rust tests; the closing line counts them.
rust_tests() {
  if (( nextest )); then
    cargo nextest run --workspace --cargo-profile "$profile" --no-fail-fast \
      --status-level fail --final-status-level slow
  else
    echo "test: cargo-nextest is not installed; running cargo test"
    local log
    log=$(mktemp)
    local status=0
    cargo test --workspace --profile "$profile" --quiet 2>&1 | tee "$log" || status=$?
    awk '/^test result:/ { for (i = 1; i <= NF; i++) if ($(i+1) ~ /^(passed|failed|ignored);?$/) n[$(i+1)] += $i }
         END { printf "Summary: %d tests run: %d passed, %d failed, %d ignored\n",
               n["passed;"] + n["failed;"], n["passed;"], n["failed;"], n["ignored;"] }' "$log"
    rm -f "$log"
    return "$status"
  fi
}
# The Rust tests and the Python cross-checks run side by side: both spend much of their time
# waiting (on child processes, sockets, FMPy's and libcosim's single-threaded runs), so neither
# keeps both cores busy alone. Each writes its own log, printed whole when both are done.
rust_log=$(mktemp)
python_log=$(mktemp)
rust_tests >"$rust_log" 2>&1 &
rust_pid=$!
# Two workers (pytest-xdist); tests/python/conftest.py gives each worker its own ports.
COSIM_BIN="$target/$out_dir/cosim" .venv/bin/python -m pytest -q -n 2 tests/python >"$python_log" 2>&1 &
python_pid=$!
rust_status=0
python_status=0
wait "$rust_pid" || rust_status=$?
wait "$python_pid" || python_status=$?
echo "test: --- Rust tests ---" >&2
cat "$rust_log" >&2
echo "test: --- Python cross-checks (FMPy, libcosimpy, fmutool, xmllint, python-control, MuJoCo, eclipse-zenoh) ---" >&2
cat "$python_log" >&2
rm -f "$rust_log" "$python_log"
(( rust_status == 0 )) || { echo "test: Rust tests failed (above)" >&2; exit "$rust_status"; }
(( python_status == 0 )) || { echo "test: Python cross-checks failed (above)" >&2; exit "$python_status"; }
stage "Rust tests and Python cross-checks passed"
cargo test --workspace --profile "$profile" --doc --quiet
stage "doctests passed"
COSIM_MEMCHECK_NO_BUILD=1 bash scripts/memcheck.sh
stage "C API clean under valgrind memcheck (fuzz, state machine, behaviour, limits, sources)"
