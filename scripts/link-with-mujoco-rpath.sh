#!/usr/bin/env sh
# Linker wrapper (see .cargo/config.toml). Artifacts that link libmujoco get an rpath to the
# MuJoCo library unpacked in .deps/, so they run without LD_LIBRARY_PATH. Everything else
# (the controller FMUs in particular) is linked untouched, keeping no machine path in it. The
# plant FMU library brings its own $ORIGIN run path (plant-fmu/build.rs: libmujoco is bundled
# beside it in the FMU) and is left with that one alone.
here=$(CDPATH= cd -- "$(dirname -- "$0")" && pwd)
for arg in "$@"; do
  case "$arg" in
    *'-rpath,$ORIGIN'*) exec "${CC:-cc}" "$@" ;;
  esac
done
for arg in "$@"; do
  case "$arg" in
    -lmujoco|*libmujoco.so*)
      exec "${CC:-cc}" "$@" "-Wl,-rpath,$(dirname -- "$here")/.deps/mujoco/lib"
      ;;
  esac
done
exec "${CC:-cc}" "$@"
