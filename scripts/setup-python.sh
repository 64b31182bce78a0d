#!/usr/bin/env bash
# Creates .venv (git-ignored) with the third-party test tools at the versions pinned in
# tests/python/requirements.txt. Re-running is a no-op unless the pins changed.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
req="$root/tests/python/requirements.txt"
venv="$root/.venv"
stamp="$venv/.requirements.sha256"

die() { echo "setup-python: $*" >&2; exit 1; }
command -v python3 >/dev/null || die "python3 is not installed; install it (e.g. 'apt-get install python3 python3-venv') and re-run."

want=$(sha256sum "$req" | cut -d' ' -f1)
if [[ -x "$venv/bin/python" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
  exit 0
fi
if [[ ! -x "$venv/bin/python" ]]; then
  python3 -m venv "$venv" || die "could not create a venv; install python3-venv and re-run."
fi
echo "setup-python: installing the pinned test tools into .venv ..." >&2
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" \
  || die "pip could not install $req (is the package registry reachable?)."
echo "$want" > "$stamp"
