#!/usr/bin/env bash
# Creates .venv (git-ignored) with the third-party test tools at the versions pinned in
# tests/python/requirements.txt (re-running is a no-op unless the pins changed), then installs
# the Python package `cosim` (python/) into it, built by maturin in the release profile the
# test command builds the workspace in, so cargo reuses that build.
#   --tools-only   the pinned tools, not the package (scripts/test.sh installs them while cargo
#                  builds, and the package after the build)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
req="$root/tests/python/requirements.txt"
venv="$root/.venv"
stamp="$venv/.requirements.sha256"
tools_only=0
[[ ${1:-} == --tools-only ]] && tools_only=1

die() { echo "setup-python: $*" >&2; exit 1; }
command -v python3 >/dev/null || die "python3 is not installed; install it (e.g. 'apt-get install python3 python3-venv') and re-run."

want=$(sha256sum "$req" | cut -d' ' -f1)
if [[ ! -x "$venv/bin/python" || ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
  if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv" || die "could not create a venv; install python3-venv and re-run."
  fi
  echo "setup-python: installing the pinned test tools into .venv ..." >&2
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" \
    || die "pip could not install $req (is the package registry reachable?)."
  echo "$want" > "$stamp"
fi
(( tools_only )) && exit 0
# The pinned maturin builds it (no isolated build environment, no download); cargo builds
# in the workspace's target folder with .cargo/config.toml (MuJoCo, the linker wrapper).
profile=${COSIM_TEST_PROFILE:-release}
echo "setup-python: installing the cosim package (python/, cargo profile $profile) into .venv ..." >&2
# maturin's build backend runs the `maturin` executable found on PATH: the venv's pinned one.
PATH="$venv/bin:$PATH" MATURIN_PEP517_ARGS="--profile $profile" "$venv/bin/python" -m pip install --quiet \
  --disable-pip-version-check --no-deps --no-build-isolation --force-reinstall "$root/python" \
  || die "could not build and install python/ (the cargo output is above)."
