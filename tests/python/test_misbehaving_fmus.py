"""The misbehaving test FMU (misbehaving_fmus.py) is what it claims to be, independently of
cosim: a valid FMI 2.0 Co-Simulation FMU (`fmpy validate` finds nothing), which FMPy simulates
normally with fault = 0 (y = the time at the end of each step), and which segfaults, aborts,
blocks or exits in fmi2DoStep at t = 1 s with the other values of `fault`, after FMPy finished
every step before it."""
from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from misbehaving_fmus import FAULTS

H = 0.01


def test_the_misbehaving_fmu_is_valid(misbehaving_fmu):
    assert validate_fmu(str(misbehaving_fmu)) == []


def test_without_a_fault_fmpy_simulates_it_to_the_end(misbehaving_fmu):
    result = simulate_fmu(str(misbehaving_fmu), stop_time=2.0, step_size=H, output_interval=H,
                          start_values={"fault": FAULTS["none"]})
    assert len(result) == 201
    # y is the end of the step just taken: t of the row.
    for t, y in result:
        assert y == pytest.approx(t, abs=1e-12)


#: FMPy stepping the FMU in a child process, printing each finished communication point.
FMPY_STEPPING = textwrap.dedent("""
    import sys
    from fmpy import simulate_fmu

    def finished(time, recorder):
        print(f"{time:.2f}", flush=True)
        return True

    simulate_fmu(sys.argv[1], stop_time=2.0, step_size=0.01, output_interval=0.01,
                 start_values={"fault": int(sys.argv[2])}, step_finished=finished)
""")


def fmpy_stepping(fmu, fault: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", FMPY_STEPPING, str(fmu), str(FAULTS[fault])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("fault,status", [("segfault", -signal.SIGSEGV),
                                          ("abort", -signal.SIGABRT),
                                          ("exit", 3)])
def test_the_fault_ends_the_process_in_the_step_from_one_second(misbehaving_fmu, fault, status):
    p = fmpy_stepping(misbehaving_fmu, fault)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == status
    # Every step up to t = 1 s finished; the one from t = 1 s did not.
    assert out.split()[-1] == "1.00"


def test_the_hang_blocks_in_the_step_from_one_second(misbehaving_fmu):
    p = fmpy_stepping(misbehaving_fmu, "hang")
    try:
        lines = []
        while not lines or lines[-1] != "1.00":
            line = p.stdout.readline()
            assert line, f"FMPy ended before t = 1 s: {p.stderr.read()}"
            lines.append(line.strip())
        # A blocked call stays blocked: a second later nothing more was printed and the process
        # still runs (a hang cannot end early, so this wait cannot make the test flaky).
        time.sleep(1.0)
        assert p.poll() is None
        p.send_signal(signal.SIGTERM)
        assert p.wait(timeout=60) == -signal.SIGTERM
        assert p.stdout.read() == ""
    finally:
        p.kill()
        p.wait()
