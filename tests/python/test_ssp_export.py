"""`cosim export-ssp` of scenarios/crane_pi.toml in third-party SSP masters.

(a) The archive: FMPy reads it (`fmpy.ssp.ssd.read_ssd`, which validates the .ssd against the
    SSP 1.0 XSD it ships) and every inline parameter set validates against the SSP 1.0
    SystemStructureParameterValues.xsd.
(b) libcosim: `CosimExecution.from_ssp_file` runs it with the base step of the
    `osp:FixedStepAlgorithm` annotation (no step size given), to the stop time, and the crane's
    x ends within 2 % of the 0.27 m reference.
(c) FMPy runs the same archive twice, and both agree with libcosim step by step:
    - a low-level loop over the archive's FMUs (fmpy.fmi2.FMU2Slave) in libcosim's fixed-step
      semantics (orchestrator/ssp/src/export.rs, "Timing"): start values, then in initialization
      mode one output→input transfer per component, exit; each step k every component steps
      from t_k = k·h_ns/1e9 by t_{k+1} − t_k with the inputs of the previous transfer, then
      all outputs are transferred. Same binaries, same inputs, same doubles: the tolerance is
      1e-9 m (and it is met exactly in practice);
    - `fmpy.ssp.simulation.simulate_ssp`, also Jacobi-like, but with `time += h`: its
      communication points drift (4.999999999999938 after 500 steps), so the waveform, whose
      output after fmi2DoStep(t, h) is its value at t + h, shows the 5 s disturbance one step
      late. Before the disturbance reaches the plant it agrees with libcosim to 1e-9; over the
      whole run it agrees to 1e-9 with the low-level loop run with the disturbance at 5.01 s,
      i.e. the only difference is that one step. (What is left is the ulp-level difference of
      h, 0.01 against t_{k+1} − t_k, in the PI's exact zero-order-hold discretization.)
"""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import ROOT, plant_fmu

SCENARIO = ROOT / "scenarios" / "crane_pi.toml"
H_NS = 10_000_000  # run.step = 0.01 s
STOP_NS = 10 * 1_000_000_000
STEPS = STOP_NS // H_NS
X_REF = 0.27


@pytest.fixture(scope="module")
def ssp(cosim_bin, tmp_path_factory) -> Path:
    for fmu in ["crane3d", "pi", "waveform", "sum"]:
        plant_fmu(fmu)  # fails with `cargo fmu` if missing
    out = tmp_path_factory.mktemp("ssp") / "crane_pi.ssp"
    proc = subprocess.run([str(cosim_bin), "export-ssp", str(SCENARIO), "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return out


# --- (a) the archive ----------------------------------------------------------------------------

def test_fmpy_reads_and_validates_the_ssd(ssp):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp), validate=True)
    assert [c.name for c in ssd.system.elements] == ["ref_x", "pi_x", "dist_ux", "sum_ux", "plant"]
    with zipfile.ZipFile(ssp) as zf:
        assert zf.namelist() == ["SystemStructure.ssd", "resources/waveform.fmu",
                                 "resources/pi.fmu", "resources/sum.fmu", "resources/crane3d.fmu"]


def test_inline_parameter_sets_validate_against_the_ssv_xsd(ssp):
    import fmpy
    from lxml import etree

    schema_dir = Path(fmpy.__file__).parent / "ssp" / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureParameterValues.xsd")))
    with zipfile.ZipFile(ssp) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    sets = root.findall(".//{http://ssp-standard.org/SSP1/SystemStructureParameterValues}ParameterSet")
    assert len(sets) == 3  # ref_x, pi_x, dist_ux
    for s in sets:
        assert schema.validate(etree.fromstring(etree.tostring(s))), schema.error_log


# --- (b) libcosim ---------------------------------------------------------------------------------

def libcosim_run(ssp: Path) -> dict[str, np.ndarray]:
    """Runs the archive in libcosim; samples of steps 1 … N (after each step)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp))  # the step comes from the .ssd
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    assert sorted(slaves) == ["dist_ux", "pi_x", "plant", "ref_x", "sum_ux"]
    series = CosimObserver.create_time_series(buffer_size=STEPS + 10)
    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=series) and execution.add_observer(observer=last)
    probes = {"plant.x": ("plant", "x"), "pi_x.u": ("pi_x", "u"), "ref_x.y": ("ref_x", "y")}
    refs = {}
    for key, (slave, var) in probes.items():
        (v,) = [v for v in execution.slave_variables(slaves[slave]) if v.name.decode() == var]
        refs[key] = (slaves[slave], v.reference)
        series.start_time_series(slaves[slave], value_reference=v.reference,
                                 variable_type=CosimVariableType.REAL)
    assert execution.simulate_until(target_time=STOP_NS)
    assert execution.status().current_time == STOP_NS
    out = {}
    for key, (slave, vr) in refs.items():
        times, numbers, values = series.time_series_real_samples(slave, vr, from_step=1,
                                                                 sample_count=STEPS)
        assert list(numbers) == list(range(1, STEPS + 1))
        assert times[0] == H_NS and times[-1] == STOP_NS
        out[key] = np.array(values)
    (x_last,) = last.last_real_values(refs["plant.x"][0], [refs["plant.x"][1]])
    assert x_last == out["plant.x"][-1]
    return out


@pytest.fixture(scope="module")
def libcosim(ssp):
    return libcosim_run(ssp)


def test_libcosim_runs_the_export_to_the_reference(libcosim):
    x = libcosim["plant.x"]
    assert abs(x[-1] - X_REF) < 0.02 * X_REF, x[-1]
    # The reference reaches the controller in step 50 (t = 0.5 s), as in `cosim run`: the
    # waveform's y after step n is r(t_n), which pi_x uses in step n + 1.
    ref = libcosim["ref_x.y"]
    assert np.all(ref[:49] == 0.0) and np.all(ref[49:] == X_REF)  # after step 50: r(0.5)


# --- (c) FMPy -------------------------------------------------------------------------------------

def _value(p):
    return {"Real": float, "Integer": int, "Boolean": lambda v: v in ("true", "1")}[p.type](p.value)


def jacobi_run(ssp: Path, tmp: Path, overrides: dict[tuple[str, str], float] | None = None):
    """The archive's FMUs in libcosim's fixed-step semantics, with FMPy's FMU2Slave.
    Returns plant.x after each of the N steps."""
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp))
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(tmp)
    comps = {}
    for c in ssd.system.elements:
        fmu = str(tmp / c.source)
        md = read_model_description(fmu)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, unzipdir=tmp / f"u_{c.name}"),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=c.name)
        variables = {v.name: v for v in md.modelVariables}
        slave.instantiate()
        for b in c.parameterBindings:
            for ps in b.parameterValues:
                for p in ps.parameters:
                    value = (overrides or {}).get((c.name, p.name), _value(p))
                    vr = [variables[p.name].valueReference]
                    {"Real": lambda: slave.setReal(vr, [float(value)]),
                     "Integer": lambda: slave.setInteger(vr, [int(value)]),
                     "Boolean": lambda: slave.setBoolean(vr, [bool(value)])}[p.type]()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        comps[c.name] = (slave, variables)
    vr = lambda comp, var: [comps[comp][1][var].valueReference]  # noqa: E731
    links = [(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections]
    inputs: dict[tuple[str, str], float] = {}

    def set_inputs(name):
        for (comp, var), value in inputs.items():
            if comp == name:
                comps[comp][0].setReal(vr(comp, var), [value])

    def transfer():
        # Outputs as they were after the step (read before any input changes), then inputs.
        values = [comps[a][0].getReal(vr(a, o))[0] for a, o, _, _ in links]
        for (_, _, b, i), value in zip(links, values):
            inputs[(b, i)] = value

    for _ in comps:  # libcosim: one iteration per simulator (and function) in init mode
        for name in comps:
            set_inputs(name)
        transfer()
    for slave, _ in comps.values():
        slave.exitInitializationMode()
    transfer()
    x = []
    for k in range(STEPS):
        t, t_next = k * H_NS / 1e9, (k + 1) * H_NS / 1e9
        for name, (slave, _) in comps.items():
            set_inputs(name)
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
        transfer()
        x.append(comps["plant"][0].getReal(vr("plant", "x"))[0])
    for slave, _ in comps.values():
        slave.terminate()
        slave.freeInstance()
    return np.array(x)


def test_fmpy_jacobi_loop_agrees_with_libcosim(ssp, libcosim, tmp_path):
    x = jacobi_run(ssp, tmp_path)
    err = np.max(np.abs(x - libcosim["plant.x"]))
    assert err <= 1e-9, err


def test_fmpy_simulate_ssp_agrees_up_to_its_late_disturbance(ssp, libcosim, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    # simulate_ssp applies only the parameter set it is given ("<component>.<name>"), so hand
    # it the archive's own bindings.
    ssd = read_ssd(str(ssp))
    params = [Parameter(name=f"{c.name}.{p.name}", type=p.type, value=_value(p))
              for c in ssd.system.elements for b in c.parameterBindings
              for ps in b.parameterValues for p in ps.parameters]
    result = simulate_ssp(str(ssp), stop_time=10.0, step_size=0.01,
                          parameter_set=ParameterSet(name="bindings", parameters=params))
    x = result["plant.x"][:STEPS]  # row i: after step i + 1 (it may run one step more)
    assert len(x) == STEPS
    lib = libcosim["plant.x"]
    # In libcosim the disturbance acts on the plant in its step from 5.01 s, the 502nd
    # (export.rs, "Timing"), so x after 501 steps is the last that must agree.
    before = slice(0, 501)
    assert np.max(np.abs(x[before] - lib[before])) <= 1e-9
    assert np.max(np.abs(x - lib)) > 1e-9  # the one-step shift is visible …
    shifted = jacobi_run(ssp, tmp_path, overrides={("dist_ux", "time"): 5.01})
    err = np.max(np.abs(x - shifted))
    assert err <= 1e-9, err  # … and is the whole difference
