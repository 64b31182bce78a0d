#!/usr/bin/env bash
# Fetches MuJoCo 3.17.0's shared library from its PyPI wheel into .deps/mujoco (git-ignored).
# mujoco-rs 7.0.0+mj-3.17.0 finds it at build time through .cargo/config.toml, binaries at run time
# through the rpath added by scripts/link-with-mujoco-rpath.sh. Re-running is a no-op.
set -euo pipefail
MUJOCO_VERSION=3.17.0
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dest="$root/.deps/mujoco"
lib="$dest/lib/libmujoco.so.$MUJOCO_VERSION"

if [[ -f "$lib" && -L "$dest/lib/libmujoco.so" ]]; then
  exit 0
fi

die() { echo "setup-mujoco: $*" >&2; exit 1; }
command -v python3 >/dev/null || die "python3 is not installed; install it (e.g. 'apt-get install python3 python3-pip') and re-run."
python3 -m pip --version >/dev/null 2>&1 || die "pip for python3 is missing; install it (e.g. 'apt-get install python3-pip') and re-run."

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "setup-mujoco: downloading the mujoco==$MUJOCO_VERSION wheel from PyPI ..." >&2
python3 -m pip download --quiet --no-deps --only-binary=:all: -d "$tmp" "mujoco==$MUJOCO_VERSION" \
  || die "could not download mujoco==$MUJOCO_VERSION from PyPI (is the package registry reachable?)."
wheel=$(ls "$tmp"/mujoco-"$MUJOCO_VERSION"-*.whl 2>/dev/null | head -n 1)
[[ -n "$wheel" ]] || die "pip did not produce a mujoco-$MUJOCO_VERSION wheel in $tmp."
python3 -m zipfile -e "$wheel" "$tmp/unpacked" || die "could not unpack $wheel."
[[ -f "$tmp/unpacked/mujoco/libmujoco.so.$MUJOCO_VERSION" ]] || die "the wheel holds no mujoco/libmujoco.so.$MUJOCO_VERSION."

rm -rf "$dest"
mkdir -p "$dest/lib"
cp "$tmp/unpacked/mujoco/libmujoco.so.$MUJOCO_VERSION" "$dest/lib/"
cp -r "$tmp/unpacked/mujoco/include" "$dest/include"
ln -s "libmujoco.so.$MUJOCO_VERSION" "$dest/lib/libmujoco.so"
echo "setup-mujoco: MuJoCo $MUJOCO_VERSION is in .deps/mujoco" >&2
