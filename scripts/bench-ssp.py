#!/usr/bin/env python3
"""Runs the same SSP in `cosim run --algorithm jacobi` and in libcosim (libcosimpy) on this
machine and prints µs per communication step for each.

Systems: crane_pi exported with `cosim export-ssp` (5 FMUs, h = 10 ms, run for 100 s: 10000 steps, so that a run
lasts long enough to measure on a loaded machine), and
chains of N pi.fmu instances (pi_i.u -> pi_{i+1}.r, h = 1 ms, 10 s: 10000 steps) for N = 1,
10 and 100. cosim's time is the run loop (`run.json` outcome.wall_time_s: stepping and writing
signals.csv), libcosim's the `simulate_until` call with a last-value observer; neither includes
loading the FMUs. The sum of the FMUs' own fmi2DoStep times comes from a separate
`cosim run --profile` run (timing every call costs the clock's ~20 ns, which is subtracted), as
does the observers' share of cosim's time (rec). The runs are interleaved (every repeat runs
every system in each way) and each figure is the median (best) of --repeat runs.

Recording's cost on the widest system: the chain of 100 is also run as a whole process (timed
from start to exit, so that a writer thread joined at the end counts) with the default outputs
(signals.csv, plot, run.mcap) and with --no-mcap (CSV only); their ratio is what run.mcap costs.

    .venv/bin/python scripts/bench-ssp.py            # uses target/release/cosim
    .venv/bin/python scripts/bench-ssp.py --cosim target/debug/cosim --repeat 1
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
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


def cosim_run(cosim: Path, ssp: Path, out: Path, profile: bool = False) -> dict:
    if out.exists():
        shutil.rmtree(out)
    subprocess.run([str(cosim), "run", str(ssp), "--algorithm", "jacobi", "--no-telemetry",
                    "-q", "--out", str(out)] + (["--profile"] if profile else []),
                   check=True, stdout=subprocess.DEVNULL)
    return json.loads((out / "run.json").read_text())


def cosim_process_s(cosim: Path, ssp: Path, out: Path, *extra: str) -> float:
    """Seconds of a whole `cosim run` process, start to exit."""
    if out.exists():
        shutil.rmtree(out)
    started = time.perf_counter()
    subprocess.run([str(cosim), "run", str(ssp), "--algorithm", "jacobi", "--no-telemetry",
                    "-q", "--out", str(out), *extra], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def cosim_us(cosim: Path, ssp: Path, out: Path) -> tuple[float, int]:
    """µs per step of the run loop (stepping and recording), not profiled."""
    run = cosim_run(cosim, ssp, out)
    steps = run["outcome"]["rows"] - 1
    return run["outcome"]["wall_time_s"] / steps * 1e6, steps


def cosim_profile(cosim: Path, ssp: Path, out: Path) -> tuple[float, float, float]:
    """From a `--profile` run: µs per step in the FMUs' own fmi2DoStep (summed over the FMUs,
    less the clock's own cost per timed call), in the observers (recording), and the ratio of
    that run's loop to its DoStep sum (the same run: no run-to-run noise; the loop less two
    clock reads per timed call)."""
    run = cosim_run(cosim, ssp, out, profile=True)
    steps = run["outcome"]["rows"] - 1
    p = run["profile"]
    clock = p["clock_overhead_s"]
    do_step = sum(max(0.0, c["total_s"] - c["calls"] * clock) for c in p["do_step"])
    calls = sum(c["calls"] for c in p["do_step"]) + steps  # + the recording's timing
    wall = run["outcome"]["wall_time_s"] - 2 * calls * clock
    return do_step / steps * 1e6, p["recording_s"] / steps * 1e6, wall / do_step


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
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-libcosim", action="store_true", help="cosim only")
    args = ap.parse_args()
    for f in ["pi", "crane3d", "waveform", "sum"]:
        if not (FMU_DIR / f"{f}.fmu").is_file():
            sys.exit(f"bench-ssp: target/fmu/{f}.fmu is missing: run `cargo fmu`")
    if not args.cosim.is_file():
        sys.exit(f"bench-ssp: {args.cosim} is missing: run `cargo build --release -p cosim --bin cosim`")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        crane = tmp / "crane_pi.ssp"
        subprocess.run([str(args.cosim), "export-ssp", str(ROOT / "scenarios" / "crane_pi.toml"),
                        "-o", str(crane), "-q", "--set", "run.stop_time=100"], check=True)
        systems = [("crane_pi", crane)]
        systems += [(f"pi chain x{n}", pi_chain(n, tmp)) for n in (1, 10, 100)]
        rows = {label: {"c": [], "d": [], "r": [], "l": [], "q": []} for label, _ in systems}
        steps = {}
        widest = systems[-1][1]
        process = {"default": [], "--no-mcap": []}
        # Interleaved: every repeat runs every system once in each way, so that a load that
        # comes and goes (CI on the same machine) spreads over all of them.
        for _ in range(args.repeat):
            for label, ssp in systems:
                r = rows[label]
                c, steps[label] = cosim_us(args.cosim, ssp, tmp / "out")
                r["c"].append(c)
                d, rec, q = cosim_profile(args.cosim, ssp, tmp / "out")
                r["q"].append(q)
                r["d"].append(d)
                r["r"].append(rec)
                if not args.no_libcosim:
                    r["l"].append(libcosim_us(ssp)[0])
            process["default"].append(cosim_process_s(args.cosim, widest, tmp / "out"))
            process["--no-mcap"].append(cosim_process_s(args.cosim, widest, tmp / "out", "--no-mcap"))
        cosim_name = (args.cosim.relative_to(ROOT) if args.cosim.is_relative_to(ROOT)
                      else args.cosim)
        print(f"cosim: {cosim_name}; median (best) of {args.repeat} interleaved runs; "
              "µs per communication step")
        print("DoStep: the sum of the FMUs' own fmi2DoStep times (cosim run --profile), the "
              "limit no master can beat; rec: the observers (CSV, plot, ...), part of cosim")
        print(f"{'system':<14} {'FMUs':>4} {'conn':>4} {'steps':>6} {'cosim':>16} "
              f"{'DoStep':>14} {'cosim/DoStep':>12} {'rec':>6} {'libcosim':>18} {'speed-up':>8} "
              f"{'ns/FMU':>7} {'ns/conn':>7}")
        for label, ssp in systems:
            r = rows[label]
            text = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
            fmus = text.count("<ssd:Component ")
            conns = text.count("<ssd:Connection ")
            c, cb = statistics.median(r["c"]), min(r["c"])
            d, db = statistics.median(r["d"]), min(r["d"])
            rec = statistics.median(r["r"])
            overhead_ns = (c - d) * 1e3
            per_fmu = f"{overhead_ns / fmus:7.0f}"
            per_conn = f"{overhead_ns / conns:7.0f}" if conns else f"{'-':>7}"
            if r["l"]:
                lib, lb = statistics.median(r["l"]), min(r["l"])
                libs, speed = f"{lib:9.2f} ({lb:7.2f})", f"{lib / c:7.1f}x"
            else:
                libs, speed = f"{'-':>18}", f"{'-':>8}"
            print(f"{label:<14} {fmus:>4} {conns:>4} {steps[label]:>6} {c:7.2f} ({cb:6.2f}) "
                  f"{d:6.2f} ({db:5.2f}) {statistics.median(r['q']):12.2f} {rec:6.2f} {libs} {speed} "
                  f"{per_fmu} {per_conn}")
        print("cosim/DoStep: in the --profile runs (loop / DoStep sum of the same run)")
        print("ns/FMU, ns/conn: the master's overhead, (cosim - DoStep) per FMU and per "
              "connection (the same overhead counted twice, not split)")
        default, csv_only = (statistics.median(process[k]) for k in ("default", "--no-mcap"))
        print(f"pi chain x100, whole process (median of {args.repeat}): default outputs "
              f"{default:.2f} s, --no-mcap {csv_only:.2f} s, ratio {default / csv_only:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
