#!/usr/bin/env bash
# Memory-safety check of the FMU's C API: the C-API modules of controller-fmu's test binary (the
# 120 000-call fuzz, the illegal-call/bad-input table, the run-time behaviour incl. threads, FMU
# states and loading the packaged library, the output limits, the sources) under valgrind
# memcheck. Any invalid read or write, use of uninitialised memory or definitely lost block fails
# the run (exit 99). "Possibly lost" blocks are not errors: the Rust test harness keeps
# per-thread data alive to exit.
#
# It runs the test binary scripts/test.sh already built: the same cargo profile
# (COSIM_TEST_PROFILE, default release) and the same package selection (--workspace, so the same
# features), so cargo finds everything fresh. With COSIM_MEMCHECK_NO_BUILD=1 (scripts/test.sh
# sets it) a rebuild is an error instead of a silent extra compile.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
command -v valgrind >/dev/null \
  || { echo "memcheck: valgrind is not installed (scripts/setup-system.sh installs it)" >&2; exit 1; }
profile=${COSIM_TEST_PROFILE:-release}
modules=(fuzz state_machine behaviour limits sources)
filters=("${modules[@]/%/::}")
# The executable cargo built for controller-fmu's integration-test target, from its JSON build
# messages (no guessing at hashed file names); a rebuilt artifact is counted.
found=$(
  cargo test --workspace --profile "$profile" --no-run --quiet --message-format=json \
    | python3 -c '
import json, sys
exe, rebuilt = None, []
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") != "compiler-artifact":
        continue
    if not m.get("fresh", True):
        rebuilt.append(m["target"]["name"])
    t = m["target"]
    if m.get("executable") and "test" in t["kind"] and t["name"] == "controller_fmu":
        exe = m["executable"]
if exe is None:
    sys.exit("memcheck: cargo built no test binary controller_fmu (controller-fmu/tests/controller_fmu/)")
print(len(rebuilt), exe)
'
)
read -r rebuilt bin <<<"$found"
if [[ $rebuilt -gt 0 ]]; then
  if [[ ${COSIM_MEMCHECK_NO_BUILD:-0} == 1 ]]; then
    echo "memcheck: cargo rebuilt $rebuilt artifacts: the test command and memcheck must build the same (profile $profile, --workspace)" >&2
    exit 1
  fi
  echo "memcheck: built $rebuilt artifacts (profile $profile)" >&2
fi
# What the filters select, listed without valgrind; every module must have tests.
mapfile -t listed < <("$bin" --list "${filters[@]}" | sed -n 's/: test$//p')
for m in "${modules[@]}"; do
  n=$(printf '%s\n' "${listed[@]}" | grep -c "^$m::" || true)
  [[ $n -gt 0 ]] || { echo "memcheck: no test in module $m:: of $bin (renamed?)" >&2; exit 1; }
done
start=$SECONDS
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# --keep-debuginfo: a leak inside a dlopen'ed and already unloaded FMU library still gets
# symbols in the report.
set +e
valgrind --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
  --show-leak-kinds=definite --keep-debuginfo=yes --quiet \
  "$bin" --test-threads 1 "${filters[@]}" >"$log" 2>&1
status=$?
set -e
grep -v '^test .* \.\.\. ok$' "$log" >&2 || true
[[ $status -eq 0 ]] || { echo "memcheck: valgrind or the tests failed (exit $status)" >&2; exit "$status"; }
# It really ran them: one "... ok" line per listed test.
ran=$(grep -cE "^test ($(IFS='|'; echo "${modules[*]}"))::.* \.\.\. ok$" "$log" || true)
[[ $ran -eq ${#listed[@]} ]] \
  || { echo "memcheck: ${#listed[@]} tests listed, $ran passed under valgrind" >&2; exit 1; }
echo "memcheck: $ran tests of ${modules[*]} clean under valgrind ($(( SECONDS - start )) s)" >&2
