"""An FMU hosted in a process of its own (`host = "process"`) that misbehaves in fmi2DoStep at
t = 1 s (misbehaving_fmus.py), run by `cosim run` as the one-FMU system of
test_fmu_faults_in_process.py:

- a crash (segfault, abort, exit) fails the run cleanly: exit 1, the error naming the
  component, the library, the signal (or the exit status), the function and the time, every row
  before t = 1 s in signals.csv and run.mcap, run.json saying `fmu-crashed` with that reason;
- a hang ends after the component's call_timeout: the host is killed, run.json says `fmu-hung`
  and names the call;
- with `on_fault = "restore"`, a crash once at t = 1 s is recovered from the last snapshot and
  the run ends with the same rows as an undisturbed one;
- in every case no host process is left running (each test tags its cosim with an environment
  variable, which the hosts inherit, and looks for it in /proc);
- the crane_pi scenario with its controller hosted gives a byte-identical signals.csv;
- an SSP system says the same with cosim's hosting annotation on a component."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest
from mcap.reader import make_reader

from conftest import ROOT, plant_fmu
from misbehaving_fmus import FAULTS
from test_fmu_faults_in_process import ROWS_BEFORE_THE_FAULT, csv_rows, run_json, scenario

HOSTED = 'host = "process"'


def tagged_env(**extra) -> tuple[dict, str]:
    tag = uuid.uuid4().hex
    return {**os.environ, "COSIM_TEST_HOST_TAG": tag, **extra}, tag


def processes_with(tag: str) -> list[int]:
    """The processes whose environment holds the tag (cosim and the hosts it started)."""
    found = []
    needle = f"COSIM_TEST_HOST_TAG={tag}".encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if needle in (entry / "environ").read_bytes().split(b"\0"):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def run(cosim_bin, toml: Path, out: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([str(cosim_bin), "run", str(toml), "--out", str(out), "--no-telemetry",
                           "--quiet"], capture_output=True, text=True, timeout=120, env=env)


def mcap_signal_rows(path: Path) -> int:
    with open(path, "rb") as f:
        reader = make_reader(f)
        return sum(1 for _, channel, _ in reader.iter_messages() if channel.topic == "/signals")


@pytest.mark.parametrize("fault,death", [("segfault", "died by SIGSEGV"),
                                         ("abort", "died by SIGABRT"),
                                         ("exit", "exited with status 3")])
def test_a_hosted_crash_fails_the_run_cleanly(misbehaving_fmu, cosim_bin, tmp_path, fault, death):
    out = tmp_path / "out"
    env, tag = tagged_env()
    p = run(cosim_bin, scenario(tmp_path, misbehaving_fmu, fault, hosting=HOSTED), out, env)
    assert p.returncode == 1, p.stderr
    reason = f"misbehave.so {death} in fmi2DoStep at t = 1.00 s"
    assert reason in p.stderr
    assert "component 'bad'" in p.stderr
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "fmu-crashed"
    assert reason in outcome["error"] and "component 'bad'" in outcome["error"]
    assert outcome["rows"] == ROWS_BEFORE_THE_FAULT
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT
    assert mcap_signal_rows(out / "run.mcap") == ROWS_BEFORE_THE_FAULT
    assert processes_with(tag) == []


def test_a_hosted_hang_ends_after_its_call_timeout(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    env, tag = tagged_env()
    toml = scenario(tmp_path, misbehaving_fmu, "hang", hosting=f"{HOSTED}\ncall_timeout = 1")
    p = run(cosim_bin, toml, out, env)
    assert p.returncode == 1, p.stderr
    assert re.search(r"misbehave\.so hangs: fmi2DoStep at t = 1\.00 s has not returned within "
                     r"the call timeout of 1 s, so its host process \d+ was killed", p.stderr)
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "fmu-hung"
    assert "fmi2DoStep" in outcome["error"] and "component 'bad'" in outcome["error"]
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT
    assert processes_with(tag) == []


def test_restore_recovers_a_crash_with_the_rows_of_an_undisturbed_run(misbehaving_fmu, cosim_bin,
                                                                       tmp_path):
    marker = tmp_path / "crashed-once"
    env, tag = tagged_env(MISBEHAVE_ONCE=str(marker))
    undisturbed = tmp_path / "undisturbed"
    undisturbed.mkdir()
    p = run(cosim_bin, scenario(undisturbed, misbehaving_fmu, "none"), undisturbed / "out", env)
    assert p.returncode == 0, p.stderr
    restored = tmp_path / "restored"
    restored.mkdir()
    # Snapshots at t = 0, 0.3, 0.6, 0.9: the crash at t = 1 s is replayed from 0.9.
    toml = scenario(restored, misbehaving_fmu, "segfault-once",
                    hosting=f'{HOSTED}\non_fault = "restore"\nsnapshot_every = 0.3')
    p = run(cosim_bin, toml, restored / "out", env)
    assert p.returncode == 0, p.stderr
    # It did crash, once, and was restored.
    assert marker.exists()
    assert "misbehave.so died by SIGSEGV in fmi2DoStep at t = 1.00 s" in p.stderr
    assert "restored its snapshot of t = 0.90 s and replayed 10 calls: recovery 1" in p.stderr
    outcome = run_json(restored / "out")["outcome"]
    assert outcome["state"] == "finished" and outcome["recoveries"] == {"bad": 1}
    # y is the FMU's state (the sum of its steps): a restart without the restore would begin
    # again from 0. The rows are those of the undisturbed run, byte for byte.
    assert len(csv_rows(restored / "out" / "signals.csv")) == 201
    assert ((restored / "out" / "signals.csv").read_bytes()
            == (undisturbed / "out" / "signals.csv").read_bytes())
    assert processes_with(tag) == []


def test_an_unknown_host_is_refused_naming_the_key(misbehaving_fmu, cosim_bin, tmp_path):
    toml = scenario(tmp_path, misbehaving_fmu, "none", hosting='host = "lab-pc"')
    p = run(cosim_bin, toml, tmp_path / "out", dict(os.environ))
    assert p.returncode == 1
    assert "fmu[0].host" in p.stderr and '"lab-pc"' in p.stderr and 'host = "process"' in p.stderr


def crane_pi(tmp_path: Path, hosted: bool) -> Path:
    """scenarios/crane_pi.toml with absolute paths, its controller hosted or not."""
    text = (ROOT / "scenarios" / "crane_pi.toml").read_text()
    text = text.replace('"../models/', f'"{ROOT}/models/')
    text = text.replace('fmu = "../target/fmu/pi.fmu"', f'fmu = "{plant_fmu("pi")}"')
    if hosted:
        text = text.replace('name = "pi_x"\n', f'name = "pi_x"\n{HOSTED}\n')
    path = tmp_path / ("hosted.toml" if hosted else "local.toml")
    path.write_text(text)
    return path


def test_crane_pi_with_its_controller_in_a_process_gives_identical_rows(cosim_bin, tmp_path):
    env, tag = tagged_env()
    csvs = []
    for hosted in (False, True):
        out = tmp_path / f"out-{hosted}"
        p = run(cosim_bin, crane_pi(tmp_path, hosted), out, env)
        assert p.returncode == 0, p.stderr
        assert run_json(out)["outcome"]["state"] == "finished"
        csvs.append((out / "signals.csv").read_bytes())
    assert csvs[0].count(b"\n") == 1002
    assert csvs[0] == csvs[1]
    assert processes_with(tag) == []


SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="misbehave"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="s"><ssd:Elements>
    <ssd:Component name="bad" source="{fmu}">
      <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
        <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
          <ssv:Parameter name="fault"><ssv:Integer value="{fault}"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet>
      </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      <ssd:Annotations><ssc:Annotation type="org.cosim.hosting">
        <cosim:Hosting xmlns:cosim="https://cosim.dev/SSP/hosting" host="process"/>
      </ssc:Annotation></ssd:Annotations>
    </ssd:Component>
  </ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="2"><ssd:Annotations>
    <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>
      <osp:FixedStepAlgorithm baseStepSize="0.01"/>
    </osp:Algorithm></ssc:Annotation>
  </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def test_an_ssp_component_is_hosted_by_its_annotation(misbehaving_fmu, cosim_bin, tmp_path):
    ssd = tmp_path / "SystemStructure.ssd"
    shutil.copy(misbehaving_fmu, tmp_path / "misbehave.fmu")
    ssd.write_text(SSD.format(fmu="misbehave.fmu", fault=FAULTS["segfault"]))
    env, tag = tagged_env()
    out = tmp_path / "out"
    p = run(cosim_bin, ssd, out, env)
    assert p.returncode == 1, p.stderr
    assert "misbehave.so died by SIGSEGV in fmi2DoStep at t = 1.00 s" in p.stderr
    assert run_json(out)["outcome"]["state"] == "fmu-crashed"
    assert run_json(out)["outcome"]["rows"] == ROWS_BEFORE_THE_FAULT
    assert processes_with(tag) == []


def test_in_a_sweep_a_hosted_crash_is_that_runs_outcome(misbehaving_fmu, cosim_bin, tmp_path):
    toml = scenario(tmp_path, misbehaving_fmu, "none", hosting=HOSTED)
    env, tag = tagged_env()
    p = subprocess.run([str(cosim_bin), "sweep", str(toml), "--set",
                        f"fmu.bad.parameters.fault=0,{FAULTS['segfault']}", "--out",
                        str(tmp_path / "sweep"), "-q", "-j", "1"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stderr
    results = {json.loads(r.read_text())["overrides"]["fmu.bad.parameters.fault"]:
               json.loads(r.read_text()) for r in (tmp_path / "sweep").glob("*/result.json")}
    assert results[0]["outcome"] == "finished"
    assert results[1]["outcome"] == "fmu-crashed"
    assert "misbehave.so died by SIGSEGV in fmi2DoStep at t = 1.00 s" in results[1]["reason"]
    assert processes_with(tag) == []
