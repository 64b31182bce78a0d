#!/usr/bin/env python3
"""Runs the same SSP in `cosim run --algorithm jacobi` and in libcosim (libcosimpy) on this
machine and prints µs per communication step for each.

Systems: crane_pi exported with `cosim export-ssp` (5 FMUs, h = 10 ms, 10 s: 1000 steps), and
chains of N pi.fmu instances (pi_i.u -> pi_{i+1}.r, h = 1 ms, 10 s: 10000 steps) for N = 1,
10 and 100. cosim's time is the run loop (`run.json` outcome.wall_time_s: stepping and writing
signals.csv), libcosim's the `simulate_until` call with a last-value observer; neither includes
loading the FMUs. Each is the best of --repeat runs.

    .venv/bin/python scripts/bench-ssp.py            # uses target/release/cosim
    .venv/bin/python scripts/bench-ssp.py --cosim target/debug/cosim --repeat 1
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "target" / "fmu"

HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" \
xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" \
xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="{name}">
  <ssd:System name="{name}">
    <ssd:Elements>
"""
COMPONENT = """      <ssd:Component name="pi_{i}" source="resources/pi.fmu">
        <ssd:Connectors>
          <ssd:Connector name="r" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="u" kind="output"><ssc:Real unit="1"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
"""
CONNECTION = ('      <ssd:Connection startElement="pi_{a}" startConnector="u" endElement="pi_{b}" '
              'endConnector="r" suppressUnitConversion="true"/>\n')
TAIL = """    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step}"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def pi_chain(n: int, out: Path, stop: float = 10.0, step: float = 0.001) -> Path:
    """An archive of n pi.fmu instances, each one's u feeding the next one's r."""
    name = f"pi_chain_{n}"
    ssd = HEAD.format(name=name)
    ssd += "".join(COMPONENT.format(i=i) for i in range(n))
    ssd += "    </ssd:Elements>\n    <ssd:Connections>\n"
    ssd += "".join(CONNECTION.format(a=i, b=i + 1) for i in range(n - 1))
    ssd += TAIL.format(stop=stop, step=step)
    if n == 1:  # an empty <ssd:Connections> is not valid SSP
        ssd = ssd.replace("    <ssd:Connections>\n    </ssd:Connections>\n", "")
    path = out / f"{name}.ssp"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.write(FMU_DIR / "pi.fmu", "resources/pi.fmu")
    return path


def cosim_us(cosim: Path, ssp: Path, out: Path) -> tuple[float, int]:
    if out.exists():
        shutil.rmtree(out)
    subprocess.run([str(cosim), "run", str(ssp), "--algorithm", "jacobi", "--no-telemetry",
                    "-q", "--out", str(out)], check=True)
    run = json.loads((out / "run.json").read_text())
    steps = run["outcome"]["rows"] - 1
    return run["outcome"]["wall_time_s"] / steps * 1e6, steps


def libcosim_us(ssp: Path) -> tuple[float, int]:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp))
    execution.add_observer(observer=CosimObserver.create_last_value())
    text = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    stop = float(text.split('stopTime="')[1].split('"')[0])
    step = float(text.split('baseStepSize="')[1].split('"')[0])
    steps = round(stop / step)
    started = time.perf_counter()
    assert execution.simulate_until(target_time=round(stop * 1e9))
    wall = time.perf_counter() - started
    return wall / steps * 1e6, steps


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cosim", type=Path, default=ROOT / "target" / "release" / "cosim")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for f in ["pi", "crane3d", "waveform", "sum"]:
        if not (FMU_DIR / f"{f}.fmu").is_file():
            sys.exit(f"bench-ssp: target/fmu/{f}.fmu is missing: run `cargo fmu`")
    if not args.cosim.is_file():
        sys.exit(f"bench-ssp: {args.cosim} is missing: run `cargo build --release -p orchestrator`")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        crane = tmp / "crane_pi.ssp"
        subprocess.run([str(args.cosim), "export-ssp", str(ROOT / "scenarios" / "crane_pi.toml"),
                        "-o", str(crane), "-q"], check=True)
        systems = [("crane_pi (5 FMUs)", crane)]
        systems += [(f"pi chain x{n}", pi_chain(n, tmp)) for n in (1, 10, 100)]
        print(f"cosim: {args.cosim.relative_to(ROOT) if args.cosim.is_relative_to(ROOT) else args.cosim}"
              f", best of {args.repeat}")
        print(f"{'system':<20} {'steps':>6} {'cosim µs/step':>14} {'libcosim µs/step':>17}")
        for label, ssp in systems:
            c = min(cosim_us(args.cosim, ssp, tmp / "out")[0] for _ in range(args.repeat))
            runs = [libcosim_us(ssp) for _ in range(args.repeat)]
            lib, steps = min(r[0] for r in runs), runs[0][1]
            print(f"{label:<20} {steps:>6} {c:>14.2f} {lib:>17.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
