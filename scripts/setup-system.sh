#!/usr/bin/env bash
# Installs the Debian packages the test suite needs, if any is missing. Re-running is a no-op.
set -euo pipefail
packages=(libxml2-utils binutils valgrind)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0
command -v apt-get >/dev/null || { echo "setup-system: apt-get not found; install ${missing[*]} by hand." >&2; exit 1; }
sudo=""; [[ $(id -u) -eq 0 ]] || sudo="sudo"
echo "setup-system: installing ${missing[*]} ..." >&2
$sudo apt-get update -qq >/dev/null
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null \
  || { echo "setup-system: apt-get could not install ${missing[*]}." >&2; exit 1; }
