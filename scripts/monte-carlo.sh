#!/usr/bin/env bash
# Regenerates docs/monte-carlo/: the Monte Carlo robustness studies of papers 001 and 002 with
# `cosim sweep` (summary.md, summary.csv and envelope.svg of each), then docs/monte-carlo.md
# indexes them. Takes a few minutes on 2 cores with a release build:
#   cargo build --release -p orchestrator --bin cosim && cargo fmu && bash scripts/monte-carlo.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
cosim=${COSIM:-target/release/cosim}
[[ -x $cosim ]] || { echo "monte-carlo: $cosim missing: cargo build --release -p orchestrator --bin cosim" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=docs/monte-carlo
mkdir -p "$out"

study() { # name scenario args...
  local name=$1 scenario=$2
  shift 2
  echo "monte-carlo: $name ($scenario $*)" >&2
  "$cosim" sweep "$scenario" "$@" --summary-only --quiet --out "$work/$name"
  mkdir -p "$out/$name"
  cp "$work/$name/summary.md" "$work/$name/summary.csv" "$work/$name/envelope.svg" "$out/$name/"
}

# Paper 001: the three link masses uniform within ±30 %, 200 runs, λ = 0.5. The study stops at
# 9.99 s, before the load step at 10 s, so the metrics are those of the reference step.
study neuroarm_pid_masses scenarios/neuroarm_pid.toml --set run.stop_time=9.99 \
  --sample 'plant.mass_scale.link1=uniform(0.7,1.3)' \
  --sample 'plant.mass_scale.link2=uniform(0.7,1.3)' \
  --sample 'plant.mass_scale.link3=uniform(0.7,1.3)' --runs 200 --seed 1 --lhs

# Paper 002: the x-axis drive's gain ×[1, 8] log-uniform and an input delay of 0…0.2 s
# (0…20 communication steps of 10 ms), 200 runs; the optimal PI against the FOPI on the same
# perturbations (same seed). The input disturbance at 5 s is switched off, so the metrics are
# those of the reference step, as in the paper's Fig. 5.
for c in pi fopi; do
  study "crane_${c}_gain_delay" "scenarios/crane_${c}.toml" --set disturbance.0.signal.final=0.0 \
    --sample 'plant.gain_scale.ux=loguniform(1,8)' \
    --sample 'plant.input_delay.ux=randint(0,20)' --runs 200 --seed 1
done
echo "monte-carlo: wrote $out" >&2
