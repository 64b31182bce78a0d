"""The Python package `cosim` (python/) against `cosim run`, against itself stepped by hand and
through snapshots, and against FMPy driving the same FMU with the same set mid-run; its
exceptions on real bad inputs; and how it behaves as a host (GIL, other threads, Ctrl-C)."""

from __future__ import annotations

import csv
import json
import pathlib
import signal
import subprocess
import sys
import textwrap
import threading
import time
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import cosim
from conftest import ROOT, plant_fmu

CRANE_PI = ROOT / "scenarios" / "crane_pi.toml"


def read_signals_csv(path: pathlib.Path) -> dict[str, list[float]]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    names = [h.rsplit(" [", 1)[0] for h in rows[0]]
    return {n: [float(r[j]) for r in rows[1:]] for j, n in enumerate(names)}


@pytest.fixture(scope="module")
def crane_run() -> cosim.Result:
    with cosim.load(CRANE_PI).instantiate() as sim:
        return sim.run()


def test_run_equals_cosim_run_signals_csv(cosim_bin, tmp_path, crane_run):
    subprocess.run(
        [cosim_bin, "run", CRANE_PI, "--no-telemetry", "--no-mcap", "-q", "--out", tmp_path],
        check=True,
    )
    expected = read_signals_csv(tmp_path / "signals.csv")
    assert crane_run.names == list(expected)
    assert len(crane_run) == 1001
    for name, column in expected.items():
        # The CSV holds round-trip text: float() of it is the double the run produced.
        assert crane_run[name].tolist() == column, name
    # The step-response metrics are run.json's, to the bit (JSON round-trips doubles).
    run_json = json.loads((tmp_path / "run.json").read_text())
    assert len(crane_run.metrics) == 2  # the reference step and the disturbance
    assert crane_run.metrics == run_json["metrics"]


def test_a_start_time_starts_the_rows_there_as_in_cosim_run(cosim_bin, tmp_path):
    subprocess.run(
        [cosim_bin, "run", CRANE_PI, "--set", "run.start_time=2.5", "--no-telemetry", "--no-mcap",
         "-q", "--out", tmp_path],
        check=True,
    )
    expected = read_signals_csv(tmp_path / "signals.csv")
    with cosim.load(CRANE_PI, set={"run.start_time": 2.5}).instantiate() as sim:
        assert sim.time == 2.5
        loaded = sim.run()
    assert loaded.time[0] == 2.5 and loaded.time[-1] == 10.0 and len(loaded) == 751
    for name, column in expected.items():
        assert loaded[name].tolist() == column, name
    built = crane_pi_in_code(start_time=2.5)
    with built.instantiate() as sim:
        assert np.array_equal(sim.run().to_numpy(), loaded.to_numpy())


def test_units_are_the_csv_headers(crane_run):
    assert crane_run.units["plant.x"] == "m"
    assert crane_run.units["time"] == "s"


def test_stepping_by_hand_gives_the_rows_of_run(crane_run):
    sim = cosim.load(CRANE_PI).instantiate()
    x = crane_run["plant.x"]
    for k in range(1000):
        assert sim.get("plant.x") == x[k], k
        sim.step()
    assert sim.time == crane_run.time[-1] == 10.0
    by_hand = sim.result()
    for name in crane_run.names:
        assert np.array_equal(by_hand[name], crane_run[name]), name
    sim.close()


def test_run_does_not_end_the_simulation(crane_run):
    sim = cosim.load(CRANE_PI).instantiate()
    sim.run()
    # At the stop time the instances are alive: read, snapshot, go back.
    assert sim.get("plant.x") == crane_run["plant.x"][-1]
    s = sim.snapshot()
    sim.restore(s)
    sim.close()
    assert sim.result()["plant.x"].tolist() == crane_run["plant.x"].tolist()
    with pytest.raises(cosim.StateError, match="closed"):
        sim.step()


def test_snapshot_restore_is_bitwise():
    sim = cosim.load(CRANE_PI).instantiate()
    sim.run(until=3.0)
    assert sim.time == 3.0
    s = sim.snapshot()
    a = sim.run().to_numpy()
    sim.restore(s)
    assert sim.time == 3.0
    b = sim.run().to_numpy()
    assert a.shape == (1001, len(sim.signals))
    assert np.array_equal(a, b)
    data = bytes(s)
    sim.close()

    fresh = cosim.load(CRANE_PI).instantiate()
    fresh.restore(cosim.Snapshot.from_bytes(data))
    c = fresh.run().to_numpy()
    assert c.shape[0] == 1001 - 300
    assert np.array_equal(c, a[300:])
    fresh.close()


def test_reset_runs_again_from_the_start(crane_run):
    sim = cosim.load(CRANE_PI).instantiate()
    sim.run(until=2.0)
    sim.reset()
    assert sim.time == 0.0
    assert np.array_equal(sim.run().to_numpy(), crane_run.to_numpy())


def fmpy_loop(
    path: pathlib.Path,
    unzip: pathlib.Path,
    steps: int,
    parameters: dict[str, float],
    inputs: dict[str, float],
    sets: dict[int, dict[str, float]],
    outputs: list[str],
    h: float = 0.01,
) -> dict[str, list[float]]:
    """One FMU through FMPy in the engine's call order: parameters in initialization mode,
    the inputs, then per step k the values of `sets[k]`, `doStep`, the outputs (row k); the row
    at the stop time repeats the last step's outputs."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path), unzipdir=str(unzip)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=path.stem,
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=steps * h)
    fmu.enterInitializationMode()
    fmu.setReal([vr[n] for n in parameters], list(parameters.values()))
    fmu.exitInitializationMode()
    fmu.setReal([vr[n] for n in inputs], list(inputs.values()))
    rows: dict[str, list[float]] = {n: [] for n in outputs}
    for k in range(steps):
        if k in sets:
            fmu.setReal([vr[n] for n in sets[k]], list(sets[k].values()))
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        for n, v in zip(outputs, fmu.getReal([vr[n] for n in outputs])):
            rows[n].append(v)
    fmu.terminate()
    fmu.freeInstance()
    return {n: r + r[-1:] for n, r in rows.items()}


def test_set_mid_run_matches_fmpy_on_pi_fmu(tmp_path):
    pi = plant_fmu("pi")
    (tmp_path / "pi_alone.toml").write_text(
        textwrap.dedent(
            f"""\
            name = "pi_alone"
            [run]
            stop_time = 3.0
            step = 0.01
            [[fmu]]
            name = "pi"
            path = "{pi}"
            parameters = {{ Kp = 2.0, Ki = 1.5 }}
            """
        )
    )
    sim = cosim.load(tmp_path / "pi_alone.toml").instantiate()
    sim.set("pi.r", 1.0)
    sim.set("pi.y", 0.25)
    sim.step(200)
    sim.set("pi.Kp", 40.0)
    u = sim.run()["pi.u"]
    before = cosim.load(tmp_path / "pi_alone.toml").instantiate()
    before.set("pi.r", 1.0)
    before.set("pi.y", 0.25)
    unchanged = before.run()["pi.u"]
    assert np.array_equal(u[:200], unchanged[:200])
    assert not np.array_equal(u[200:], unchanged[200:])

    # FMPy, the same calls in the engine's order: the inputs, a step, the output is row k.
    theirs = fmpy_loop(
        pi, tmp_path / "pi", 300, {"Kp": 2.0, "Ki": 1.5}, {"r": 1.0, "y": 0.25},
        {200: {"Kp": 40.0}}, ["u"],
    )
    np.testing.assert_allclose(u, theirs["u"], rtol=0, atol=1e-12)


def test_result_forms(crane_run):
    structured = crane_run.to_numpy(structured=True)
    assert structured.dtype.names[0] == "time"
    assert np.array_equal(structured["plant.x"], crane_run["plant.x"])
    table = crane_run.to_numpy()
    assert table.shape == (1001, len(crane_run.names))
    df = crane_run.to_pandas()
    assert df.index.name == "time"
    assert np.array_equal(df.to_numpy(), table[:, 1:])
    assert df.attrs["units"]["plant.x"] == "m"
    arrow = crane_run.to_arrow()
    assert arrow.schema.field("plant.x").metadata == {b"unit": b"m"}
    assert arrow.column("plant.x").to_pylist() == crane_run["plant.x"].tolist()
    frame = crane_run.to_polars()
    assert frame.columns == crane_run.names
    assert np.array_equal(frame.to_numpy(), table)


def test_profile_counts_each_fmus_steps():
    with cosim.load(CRANE_PI).instantiate(profile=True) as sim:
        sim.run(until=1.0)
        profile = sim.profile()
        assert cosim.load(CRANE_PI).instantiate().profile() is None
    # The native plant is not timed; the PI FMU stepped once per communication step.
    assert [(e["name"], e["calls"]) for e in profile["do_step"]] == [("pi_x", 100)]
    assert profile["do_step_total_s"] == profile["do_step"][0]["total_s"] > 0


def test_variables_are_the_model_description_and_the_ports(crane_run):
    from fmpy import read_model_description as fmpy_description

    system = crane_pi_in_code()
    pi = system.variables("pi_x")
    assert [v.name for v in cosim.read_model_description(plant_fmu("pi"))] == [v.name for v in pi]
    theirs = fmpy_description(str(plant_fmu("pi"))).modelVariables
    assert [v.name for v in pi] == [v.name for v in theirs]
    for mine, v in zip(pi, theirs):
        assert (mine.causality, mine.type, mine.unit) == (v.causality, v.type, v.unit or ""), v.name
        if v.start is not None and v.type == "Real":
            assert mine.start == float(v.start), v.name
        elif v.start is not None and v.type == "Boolean":
            assert mine.start == (v.start in ("true", "1", True)), v.name
    # The plant's and the source's ports, with the units the run's columns carry.
    for component in ("plant", "ref"):
        ports = system.variables(component)
        outputs = [v for v in ports if v.causality == "output"]
        assert outputs
        for v in outputs:
            assert crane_run.units[f"{component}.{v.name}"] == v.unit, v.name
    assert {"ux", "uy"} <= {v.name for v in system.variables("plant") if v.causality == "input"}
    with pytest.raises(cosim.UnknownVariableError, match="pi_x"):
        system.variables("pi")


def test_from_toml_equals_the_file_load(crane_run):
    system = cosim.System.from_toml(CRANE_PI.read_text(), base_dir=CRANE_PI.parent)
    with system.instantiate() as sim:
        assert np.array_equal(sim.run().to_numpy(), crane_run.to_numpy())
    with pytest.raises(cosim.ScenarioError, match="stop_tim"):
        cosim.System.from_toml('name = "x"\n[run]\nstop_tim = 1.0\nstep = 0.1\n')


def test_fmu_messages_go_to_logging_not_to_stderr(caplog, capfd):
    import logging

    with caplog.at_level(logging.DEBUG, logger="cosim.fmu"):
        with cosim.load(CRANE_PI).instantiate(debug_logging=True) as sim:
            sim.step(2)
    mine = [r for r in caplog.records if r.name == "cosim.fmu.pi_x"]
    assert any("instantiated" in r.getMessage() for r in mine), caplog.records
    assert "instantiated" not in capfd.readouterr().err


def test_telemetry_is_off_by_default_and_publishes_every_row_when_asked():
    import zenoh

    from conftest import free_port

    def client(port: int) -> zenoh.Config:
        conf = zenoh.Config()
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        return conf

    port = free_port()
    with cosim.load(CRANE_PI).instantiate():
        with pytest.raises(Exception):  # nothing listens: the default publishes nothing
            zenoh.open(client(port))
    frames: dict[int, np.ndarray] = {}
    lock = threading.Lock()

    def on_frame(sample):
        data = bytes(sample.payload.to_bytes())
        with lock:
            frames[int.from_bytes(data[:8], "little")] = np.frombuffer(data[8:], dtype="<f8")

    with cosim.load(CRANE_PI).instantiate(telemetry={"listen": [f"tcp/127.0.0.1:{port}"]}) as sim:
        with zenoh.open(client(port)) as session:
            sub = session.declare_subscriber("cosim/crane_pi/frame", on_frame)
            # Step until the subscription has reached the run (one frame per row), then run.
            while not frames and sim.time < 5.0:
                sim.step()
                time.sleep(0.01)
            result = sim.run()
            # The metadata `cosim run` publishes, answered to a query (a late subscriber).
            replies = [r.ok for r in session.get("cosim/crane_pi/meta", timeout=5.0)]
            meta = json.loads(next(r for r in replies if r is not None).payload.to_bytes())
            sim.close()
            deadline = time.time() + 30
            while 1000 not in frames and time.time() < deadline:
                time.sleep(0.05)
            sub.undeclare()
    assert [s["name"] for s in meta["signals"]] == result.names
    assert meta["name"] == "crane_pi" and meta["stop_time"] == 10.0
    rows = result.to_numpy()
    first = min(frames)
    assert first < 500 and sorted(frames) == list(range(first, 1001))
    for k, values in frames.items():
        assert np.array_equal(values, rows[k]), k


def test_record_subset_and_every():
    sim = cosim.load(CRANE_PI).instantiate(record=["plant.*"], every=10)
    r = sim.run()
    assert r.names[0] == "time" and all(n.startswith("plant.") for n in r.names[1:])
    assert len(r) == 101 and r.time[-1] == 10.0


# --- exceptions, one per class, each from a bad input a user would make ------------------------

def scenario_with(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_missing_fmu_is_an_fmu_error(tmp_path):
    path = scenario_with(
        tmp_path,
        """\
        name = "missing"
        [run]
        stop_time = 1.0
        step = 0.01
        [[fmu]]
        name = "pi"
        path = "no/such.fmu"
        """,
    )
    with pytest.raises(cosim.FmuError, match=r"no/such\.fmu.*cargo fmu") as e:
        cosim.load(path).instantiate()
    assert isinstance(e.value, cosim.CosimError)


def test_unit_mismatch_is_a_wiring_error(tmp_path):
    path = scenario_with(
        tmp_path,
        f"""\
        name = "units"
        [run]
        stop_time = 1.0
        step = 0.01
        [[fmu]]
        name = "crane"
        path = "{plant_fmu('crane3d')}"
        [[fmu]]
        name = "pi"
        path = "{plant_fmu('pi')}"
        [[connection]]
        from = "crane.alpha"
        to = "pi.y"
        """,
    )
    with pytest.raises(cosim.WiringError, match="crane.alpha"):
        cosim.load(path).instantiate()


def test_algebraic_loop_is_a_wiring_error_naming_the_cycle(tmp_path):
    # Two sum FMUs (y = ka·a + kb·b, direct feedthrough) feeding each other.
    path = scenario_with(
        tmp_path,
        f"""\
        name = "loop"
        [run]
        stop_time = 1.0
        step = 0.01
        [[fmu]]
        name = "s1"
        path = "{plant_fmu('sum')}"
        [[fmu]]
        name = "s2"
        path = "{plant_fmu('sum')}"
        [[connection]]
        from = "s1.y"
        to = "s2.a"
        [[connection]]
        from = "s2.y"
        to = "s1.a"
        """,
    )
    with pytest.raises(cosim.WiringError, match="algebraic loop") as e:
        cosim.load(path).instantiate()
    assert "s1" in str(e.value) and "s2" in str(e.value) and "jacobi" in str(e.value)


def test_unstable_plant_is_an_unstable_error():
    # A rail drive 1e12 times as strong: MuJoCo flags the accelerations (mjWARN_BADQACC).
    sim = cosim.load(CRANE_PI, set={"plant.gain_scale.ux": 1e12}).instantiate()
    with pytest.raises(cosim.UnstableError) as e:
        sim.run()
    assert isinstance(e.value, cosim.PlantError)
    assert len(sim.result()) > 0


def test_unknown_name_is_an_unknown_variable_error_listing_the_names():
    sim = cosim.load(CRANE_PI).instantiate()
    with pytest.raises(cosim.UnknownVariableError, match="plant.x") as e:
        sim.get("plnat.x")
    assert isinstance(e.value, KeyError)
    assert str(e.value).startswith("'plnat.x'")


def test_bad_scenario_key_is_a_scenario_error():
    with pytest.raises(cosim.ScenarioError, match="run.stop_time"):
        cosim.load(CRANE_PI, set={"run.stop_time": -1.0})


def test_set_on_a_connected_input_is_a_wiring_error():
    sim = cosim.load(CRANE_PI).instantiate()
    with pytest.raises(cosim.WiringError, match="override"):
        sim.set("pi_x.y", 0.0)


def test_snapshot_of_an_ended_run_is_a_state_error():
    sim = cosim.load(CRANE_PI).instantiate()
    sim.step()
    sim.close()
    with pytest.raises(cosim.StateError):
        sim.snapshot()
    with pytest.raises(cosim.StateError, match="COSIMSNP"):
        cosim.Snapshot.from_bytes(b"not a snapshot")


# --- a polite host --------------------------------------------------------------------------

LONG = {"run.stop_time": 200.0}


def test_a_python_thread_runs_during_run_and_get_is_busy():
    sim = cosim.load(CRANE_PI, set=LONG).instantiate()
    counted, busy, started = [0], [], threading.Event()
    done = threading.Event()

    def other():
        started.set()
        while not done.is_set():
            counted[0] += 1
            if not busy:
                try:
                    sim.get("plant.x")
                except cosim.BusyError as e:
                    busy.append(e)

    t = threading.Thread(target=other)
    t.start()
    started.wait()
    sim.run()
    done.set()
    t.join()
    # The thread ran while run() held the simulation: it counted and met BusyError.
    assert counted[0] > 0
    assert busy and isinstance(busy[0], cosim.CosimError)
    assert sim.time == 200.0


def test_two_simulations_in_two_threads_give_their_rows_alone(crane_run):
    results = {}

    def one(key):
        with cosim.load(CRANE_PI).instantiate() as sim:
            results[key] = sim.run().to_numpy()

    threads = [threading.Thread(target=one, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        assert np.array_equal(results[k], crane_run.to_numpy())


def test_sigint_stops_run_with_keyboard_interrupt_and_keeps_the_rows():
    program = textwrap.dedent(
        f"""\
        import os, signal, threading, cosim
        # A shell's background job (scripts/test.sh runs pytest so) starts with SIGINT ignored,
        # and Python then leaves it ignored: give it Python's own handler, as in a terminal.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sim = cosim.load({str(CRANE_PI)!r}, set={{"run.stop_time": 1e6}}).instantiate()
        sim.step()  # the FMUs are loaded: the interrupt lands inside run()
        threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
        try:
            sim.run()
        except KeyboardInterrupt:
            r = sim.result()
            assert 1 < len(r) and r.time[-1] < sim.time <= 1e6, (len(r), sim.time)
            print("interrupted at", sim.time)
        else:
            raise SystemExit("run() was not interrupted")
        """
    )
    out = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "interrupted at" in out.stdout


def test_stubs_match_the_module():
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "cosim._native", "--ignore-missing-stub"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


# --- a system built in code ---------------------------------------------------------------------

def crane_pi_in_code(start_time: float = 0.0) -> cosim.System:
    """scenarios/crane_pi.toml, section by section (telemetry off, as load() leaves it)."""
    system = cosim.System(step=0.01, stop_time=10.0, start_time=start_time, name="crane_pi")
    system.add_plant("plant", ROOT / "models" / "crane3d.xml")
    system.add_fmu(
        "pi_x", plant_fmu("pi"), parameters={"Kp": 25.32, "Ki": 31.1, "limit": True}
    )
    system.add_source(
        "ref", {"x": {"kind": "step", "time": 0.5, "initial": 0.0, "final": 0.27}}, units={"x": "m"}
    )
    system.connect("ref.x", "pi_x.r")
    system.connect("plant.x", "pi_x.y")
    system.connect("pi_x.u", "plant.ux")
    system.disturb("plant.ux", {"kind": "step", "time": 5.0, "initial": 0.0, "final": 0.3})
    return system


def test_system_built_in_code_equals_the_toml_load(crane_run):
    system = crane_pi_in_code()
    assert system.components == cosim.load(CRANE_PI).components
    with system.instantiate() as sim:
        built = sim.run()
    assert built.names == crane_run.names
    assert np.array_equal(built.to_numpy(), crane_run.to_numpy())


def test_simulate_with_parameters_equals_a_set_at_load():
    by_load = cosim.load(CRANE_PI, set={"controller.pi_x.parameters.Kp": 30.0}).instantiate().run()
    one_call = cosim.simulate(crane_pi_in_code(), parameters={"pi_x.Kp": 30.0})
    assert np.array_equal(one_call["plant.x"], by_load["plant.x"])


def test_a_bad_key_in_code_is_a_scenario_error_naming_it():
    system = cosim.System(step=0.01, stop_time=1.0)
    with pytest.raises(cosim.ScenarioError, match="gain_scal"):
        system.add_plant("plant", ROOT / "models" / "crane3d.xml", gain_scal={"ux": 2.0})
    system.add_fmu("pi", plant_fmu("pi"), parameters={"Kq": 1.0})
    with pytest.raises(cosim.ScenarioError, match="Kq"):
        system.instantiate()


def test_export_ssp_runs_as_the_system(tmp_path, crane_run):
    system = cosim.load(CRANE_PI)
    system.export_ssp(tmp_path / "crane_pi.ssp")
    with cosim.load(tmp_path / "crane_pi.ssp").instantiate() as sim:
        exported = sim.run()
    assert np.array_equal(exported["plant.x"], crane_run["plant.x"])
    # The system built in code exports as the same SSP system as its TOML file.
    crane_pi_in_code().export_ssp(tmp_path / "built.ssp")
    ssd = [
        zipfile.ZipFile(tmp_path / f).read("SystemStructure.ssd")
        for f in ("crane_pi.ssp", "built.ssp")
    ]
    assert ssd[0] == ssd[1]


def test_ssp_exported_from_code_runs_in_jacobi_as_in_libcosim_and_cosim_run(cosim_bin, tmp_path):
    from test_ssp_parity import bits, cosim_run, libcosim_run

    for fmu in ("crane3d", "waveform", "sum"):
        plant_fmu(fmu)
    ssp = tmp_path / "built.ssp"
    crane_pi_in_code().export_ssp(ssp)
    with cosim.load(ssp, algorithm="jacobi").instantiate() as sim:
        ours = sim.run()
    probes = ["plant.x", "pi_x.u"]
    theirs = libcosim_run(ssp, 1000, 10_000_000_000, probes)
    cli = cosim_run(cosim_bin, ssp, tmp_path / "out")
    for probe in probes:
        # libcosim's sample n is after step n, our row n.
        assert np.array_equal(bits(ours[probe][1:]), bits(theirs[probe])), probe
        assert np.array_equal(bits(ours[probe]), bits(cli[probe])), probe
    assert np.array_equal(ours.time, cli["time"])


# --- sweeps on all cores --------------------------------------------------------------------

KP_KEY = "controller.pi_x.parameters.Kp"
KP = [10.0 + 2.0 * i for i in range(20)]


def without_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall [s]"} for r in rows]


def test_sweep_on_two_threads_equals_the_runs_one_by_one():
    system = cosim.load(CRANE_PI)
    parallel = cosim.sweep(system, grid={KP_KEY: KP[:6]}, jobs=2, record=["plant.x"])
    sequential = cosim.sweep(system, grid={KP_KEY: KP[:6]}, jobs=1, record=["plant.x"])
    assert without_wall(parallel.rows) == without_wall(sequential.rows)
    assert [r["run"] for r in parallel.rows] == [f"run-{i}" for i in range(6)]
    for row in parallel.rows:
        alone = cosim.load(CRANE_PI, set={KP_KEY: row[KP_KEY]}).instantiate().run()
        assert np.array_equal(parallel.results[row["run"]]["plant.x"], alone["plant.x"])
        assert row["outcome"] == "finished"


def read_csv_rows(path: pathlib.Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_sampled_sweep_is_the_same_under_every_reuse_and_has_the_metrics_of_cosim_sweep(
    cosim_bin, tmp_path
):
    args = ["--sample", f"{KP_KEY}=loguniform(10,40)", "--runs", "20", "--seed", "1"]
    subprocess.run(
        [cosim_bin, "sweep", "plan", CRANE_PI, *args, "-o", tmp_path / "plan.json"], check=True
    )
    import json

    plan = json.loads((tmp_path / "plan.json").read_text())
    subprocess.run(
        [cosim_bin, "sweep", CRANE_PI, *args, "--out", tmp_path / "sweep", "-q", "--summary-only"],
        check=True,
    )
    expected = read_csv_rows(tmp_path / "sweep" / "sweep.csv")

    system = cosim.load(CRANE_PI)
    sweeps = {
        reuse: cosim.sweep(system, sample={KP_KEY: "loguniform(10,40)"}, n=20, seed=1, reuse=reuse)
        for reuse in ("library", "instance", "none")
    }
    # Each FMU fresh per run, loaded once, or reset through fmi2Reset: the same doubles.
    assert without_wall(sweeps["library"].rows) == without_wall(sweeps["none"].rows)
    assert without_wall(sweeps["library"].rows) == without_wall(sweeps["instance"].rows)
    assert sweeps["instance"].notes == []  # every FMU of crane_pi survives its reset
    with pytest.raises(cosim.ScenarioError, match="instance"):
        cosim.sweep(system, grid={KP_KEY: KP[:2]}, reuse="reset")
    swept = sweeps["instance"]
    assert [r["run"] for r in swept.rows] == [r["id"] for r in plan["runs"]]
    assert [r[KP_KEY] for r in swept.rows] == [r["overrides"].get(KP_KEY) for r in plan["runs"]]
    assert len(expected) == len(swept.rows) == 21  # the nominal run and 20 samples
    for mine, theirs in zip(swept.rows, expected):
        assert mine["run"] == theirs["run"]
        for column, text in theirs.items():
            if column in ("run", "wall [s]"):
                continue
            if column in ("outcome", "reason"):
                assert (mine[column] or "") == text, column
            elif column == KP_KEY:
                assert mine[column] == (float(text) if text else None), column
            elif text == "":
                assert mine.get(column) is None, column
            else:
                assert mine[column] == float(text), column
    table = swept.table
    assert list(table["run"]) == [r["run"] for r in expected]


# --- the README's "From Python" snippets, as printed --------------------------------------------

def readme_python_snippets() -> list[str]:
    import re

    text = (ROOT / "README.md").read_text()
    start = text.index("## From Python")
    end = text.find("\n## ", start + 1)
    return re.findall(r"```python\n(.*?)```", text[start:end], re.S)


def run_snippet(code: str) -> str:
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_readme_snippets_run_as_printed(crane_run):
    import re

    first, second = readme_python_snippets()
    out = run_snippet(first)
    x = float(re.search(r"x\(10 s\) = (\S+) m", out).group(1))
    assert x == round(float(crane_run["plant.x"][-1]), 4)
    out = run_snippet(second)
    assert re.search(r"built in code: x\(10 s\) = 0\.2\d+ m", out), out
    assert len(re.findall(r"^run-\d .* finished IAE \d", out, re.M)) == 4, out


def test_set_mid_run_on_crane_and_pi_matches_an_fmpy_loop_of_crane3d_and_pi_fmu():
    """crane_pi with Kp set to 40 before step 200, in cosim (native crane) and in FMPy's loop of
    crane3d.fmu + pi.fmu in the engine's call order (the plant FMU steps as the native plant)."""
    import tomllib

    from test_plant_fmu_closed_loop import assert_reproduces, run_like_the_engine

    sim = cosim.load(CRANE_PI).instantiate()
    sim.step(200)
    sim.set("pi_x.Kp", 40.0)
    ours = sim.run()

    def set_kp(k, slaves):
        if k == 200:
            slaves["pi_x"].fmu.setReal(slaves["pi_x"].vrs(["Kp"]), [40.0])

    theirs = run_like_the_engine(tomllib.loads(CRANE_PI.read_text()), CRANE_PI.parent, set_kp)
    assert_reproduces({n: ours[n] for n in theirs}, theirs)
    nominal = cosim.load(CRANE_PI).instantiate().run()
    assert np.array_equal(ours["plant.x"][:201], nominal["plant.x"][:201])
    assert not np.array_equal(ours["plant.x"], nominal["plant.x"])


# --- a third-party FMU (pythonfmu) ------------------------------------------------------------

@pytest.fixture(scope="module")
def gain_fmu(tmp_path_factory) -> pathlib.Path:
    from test_importer_pythonfmu import SLAVE

    folder = tmp_path_factory.mktemp("pythonfmu")
    (folder / "Gain.py").write_text(SLAVE)
    subprocess.run(
        [sys.executable, "-m", "pythonfmu", "build", "-f", "Gain.py", "-d", "."],
        cwd=folder,
        check=True,
        capture_output=True,
    )
    return folder / "Gain.fmu"


def test_set_mid_run_on_a_pythonfmu_fmu_matches_fmpy(gain_fmu, tmp_path):
    system = cosim.System(step=0.01, stop_time=1.0)
    system.add_fmu("gain", gain_fmu, parameters={"k": 3.0})
    sim = system.instantiate()
    sim.set("gain.u", 0.1)
    sim.step(50)
    sim.set("gain.k", 5.0)
    sim.set("gain.u", 0.2)
    ours = sim.run()
    sim.close()

    theirs = fmpy_loop(
        gain_fmu, tmp_path / "gain", 100, {"k": 3.0}, {"u": 0.1},
        {50: {"k": 5.0, "u": 0.2}}, ["y", "iu"],
    )
    np.testing.assert_allclose(ours["gain.y"], theirs["y"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours["gain.iu"], theirs["iu"], rtol=0, atol=1e-12)
    assert ours["gain.y"][49] == pytest.approx(0.3) and ours["gain.y"][50] == pytest.approx(1.0)


def test_snapshot_of_an_fmu_that_cannot_save_state_is_a_state_error_naming_it(gain_fmu):
    system = cosim.System(step=0.01, stop_time=1.0)
    system.add_fmu("gain", gain_fmu)
    with system.instantiate() as sim:
        sim.step(3)
        with pytest.raises(cosim.StateError, match="gain"):
            sim.snapshot()


def test_run_scenario_writes_what_cosim_run_writes(cosim_bin, tmp_path):
    import json

    subprocess.run(
        [cosim_bin, "run", CRANE_PI, "--no-telemetry", "-q", "--out", tmp_path / "cli"],
        check=True,
    )
    report = cosim.run_scenario(CRANE_PI, tmp_path / "py")
    assert report.csv == tmp_path / "py" / "signals.csv" and report.rows == 1001
    cli = tmp_path / "cli"
    assert report.csv.read_bytes() == (cli / "signals.csv").read_bytes()
    assert report.plot.read_bytes() == (cli / "plot.svg").read_bytes()
    assert report.mcap is not None and report.mcap.exists()
    theirs = json.loads((cli / "run.json").read_text())
    ours = json.loads(report.run_json.read_text())
    assert ours["metrics"] == theirs["metrics"] == report.metrics
    for run_json in (ours, theirs):
        run_json["outcome"].pop("wall_time_s")
    assert ours["outcome"] == theirs["outcome"]


# --- installation ----------------------------------------------------------------------------

def test_the_wheel_is_self_contained_and_runs_in_a_fresh_venv_outside_the_repository(
    tmp_path, crane_run
):
    import importlib.metadata
    import os
    import zipfile

    # The wheel pip builds of python/ (with the venv's pinned maturin, in the profile
    # scripts/setup-python.sh built, so cargo has nothing left to compile).
    venv_bin = pathlib.Path(sys.executable).parent
    env = dict(os.environ, PATH=f"{venv_bin}{os.pathsep}{os.environ['PATH']}")
    profile = os.environ.get("COSIM_TEST_PROFILE", "release")
    env["MATURIN_PEP517_ARGS"] = f"--profile {profile}"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
         "-w", tmp_path / "wheels", ROOT / "python"],
        env=env, check=True, capture_output=True,
    )
    (wheel,) = (tmp_path / "wheels").glob("cosim_engine-*-cp311-abi3-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        assert "cosim/libmujoco.so.3.17.0" in names and "cosim/py.typed" in names
        z.extract("cosim/_native.abi3.so", tmp_path / "unpacked")
    dynamic = subprocess.run(
        ["readelf", "-d", tmp_path / "unpacked" / "cosim" / "_native.abi3.so"],
        capture_output=True, text=True, check=True,
    ).stdout
    run_paths = [line for line in dynamic.splitlines() if "RUNPATH" in line or "RPATH" in line]
    assert len(run_paths) == 1 and run_paths[0].endswith("[$ORIGIN]"), run_paths

    # A fresh venv outside the repository, the wheel and numpy, then a crane run from there.
    subprocess.run([sys.executable, "-m", "venv", tmp_path / "venv"], check=True)
    python = tmp_path / "venv" / "bin" / "python"
    numpy_pin = f"numpy=={importlib.metadata.version('numpy')}"
    subprocess.run(
        [python, "-m", "pip", "install", "--quiet", "--no-deps", wheel, numpy_pin],
        check=True, capture_output=True,
    )
    program = (
        "import cosim; "
        f"r = cosim.load({str(CRANE_PI)!r}).instantiate().run(); "
        "print(repr(float(r['plant.x'][-1])), cosim.__file__)"
    )
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "LD_"))}
    out = subprocess.run(
        [python, "-c", program], cwd=tmp_path, env=clean, capture_output=True, text=True,
        check=True,
    ).stdout.split()
    assert float(out[0]) == float(crane_run["plant.x"][-1])
    assert out[1].startswith(str(tmp_path / "venv"))


def test_the_benchmark_script_runs_and_checks_its_outputs():
    # Its figures are for an idle machine; here it only must run, its outputs checked equal.
    script = ROOT / "scripts" / "bench-python.py"
    out = subprocess.run(
        [sys.executable, script, "--repeat", "1", "--runs", "2", "--steps", "200",
         "--cofmupy-stop", "1.0"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "| pi.fmu: Simulation.run() |" in out.stdout and "runs/s" in out.stdout, out.stdout
    # CoFmuPy (in its own venv) gave the same trajectories, then was timed beside cosim.
    assert "CoFmuPy 1.0.0 do_step |" in out.stdout and "cosim sweep (CLI) |" in out.stdout


def test_sigint_stops_a_sweep_with_keyboard_interrupt():
    program = textwrap.dedent(
        f"""\
        import os, signal, threading, cosim
        # A shell's background job (scripts/test.sh runs pytest so) starts with SIGINT ignored,
        # and Python then leaves it ignored: give it Python's own handler, as in a terminal.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        system = cosim.load({str(CRANE_PI)!r})
        threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()
        try:
            cosim.sweep(system, grid={{"run.stop_time": [1e5, 1e5]}}, jobs=2)
        except KeyboardInterrupt:
            print("interrupted")
        else:
            raise SystemExit("sweep() was not interrupted")
        """
    )
    out = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "interrupted" in out.stdout
