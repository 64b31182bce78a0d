#!/usr/bin/env bash
# Memory-safety check of the FMU's C API: the controller-fmu C-API test binaries (the
# 120 000-call fuzz, the illegal-call/bad-input table, the run-time behaviour incl. threads, FMU
# states and loading the packaged library, the output limits) under valgrind memcheck. Any invalid
# read or write, use of uninitialised memory or definitely lost block fails the run (exit 99).
# "Possibly lost" blocks are not errors: the Rust test harness keeps per-thread data alive to exit.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
command -v valgrind >/dev/null \
  || { echo "memcheck: valgrind is not installed (scripts/setup-system.sh installs it)" >&2; exit 1; }
tests=(fuzz state_machine behaviour limits sources)
# The executables cargo built for those test targets, from its JSON build messages (no guessing
# at hashed file names).
mapfile -t binaries < <(
  cargo test -p controller-fmu --no-run --quiet --message-format=json \
    | python3 -c '
import json, sys
wanted = set(sys.argv[1:])
found = {}
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("executable") and "test" in m["target"]["kind"]:
        if m["target"]["name"] in wanted:
            found[m["target"]["name"]] = m["executable"]
missing = wanted - found.keys()
if missing:
    sys.exit("memcheck: cargo built no test binary for " + ", ".join(sorted(missing)))
for name in sys.argv[1:]:
    print(found[name])
' "${tests[@]}"
)
# A failure inside the process substitution does not stop the script: check the count instead.
[[ ${#binaries[@]} -eq ${#tests[@]} ]] \
  || { echo "memcheck: expected ${#tests[@]} test binaries, got ${#binaries[@]}" >&2; exit 1; }
for bin in "${binaries[@]}"; do
  start=$SECONDS
  # --keep-debuginfo: a leak inside a dlopen'ed and already unloaded FMU library still gets
  # symbols in the report.
  valgrind --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite --keep-debuginfo=yes --quiet \
    "$bin" --test-threads 1 --quiet
  echo "memcheck: $(basename "$bin") clean ($(( SECONDS - start )) s)" >&2
done
