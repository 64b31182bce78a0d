"""Systems of FMUs this project did not write: PythonFMU builds a setpoint, a PI controller and a
first-order-lag plant, and `cosim run` closes the loop from a general-form TOML and from an SSP.

(a) TOML: `[[fmu]]` entries and `[[connection]]`s (with a `[[reference]]`, and with the setpoint
    FMU), algorithm = "jacobi" (PythonFMU writes `<Unknown>` outputs without `dependencies`, so
    every output counts as direct feedthrough and Gauss-Seidel rightly finds an algebraic
    loop). The response equals the discrete solution of the loop computed here exactly as the
    FMUs compute it.
(b) SSP: the same three-FMU system written by hand (SystemStructure.ssd + resources/*.fmu, the
    OSP annotations spelled as orchestrator/ssp/src/write.rs documents). libcosimpy runs it and
    agrees with the TOML run; `cosim run X.ssp` must give the TOML run's signals exactly.
(c) Tolerance: the lag's modelDescription.xml bent the ways real-world FMUs bend FMI 2.0 loads
    with exactly one warning naming the deviation; what would run wrong is refused.

PythonFMU's binary expects the Python runtime in the host process, so `cosim` runs with
libpython preloaded (as in test_importer_pythonfmu.py)."""
from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import pytest

H = 0.01
STEPS = 200
KP, KI, T, R = 2.0, 1.5, 0.5, 1.0

SOURCES = {
    "Setpoint": '''
        from pythonfmu import Fmi2Causality, Fmi2Slave, Real


        class Setpoint(Fmi2Slave):
            """r = value, from initialisation on."""

            def __init__(self, **kwargs):
                super().__init__(**kwargs)
                self.value = 0.0
                self.r = 0.0
                self.register_variable(Real("value", causality=Fmi2Causality.parameter, variability="tunable"))
                self.register_variable(Real("r", causality=Fmi2Causality.output))

            def exit_initialization_mode(self):
                self.r = self.value

            def do_step(self, current_time, step_size):
                self.r = self.value
                return True
    ''',
    "PI": '''
        from pythonfmu import Fmi2Causality, Fmi2Slave, Real


        class PI(Fmi2Slave):
            """u = Kp e + I, I += Ki e h, e = r - y of the step's inputs (forward Euler)."""

            def __init__(self, **kwargs):
                super().__init__(**kwargs)
                self.Kp = 1.0
                self.Ki = 0.0
                self.r = 0.0
                self.y = 0.0
                self.u = 0.0
                self.i = 0.0
                self.register_variable(Real("Kp", causality=Fmi2Causality.parameter, variability="tunable"))
                self.register_variable(Real("Ki", causality=Fmi2Causality.parameter, variability="tunable"))
                self.register_variable(Real("r", causality=Fmi2Causality.input))
                self.register_variable(Real("y", causality=Fmi2Causality.input))
                self.register_variable(Real("u", causality=Fmi2Causality.output))

            def do_step(self, current_time, step_size):
                e = self.r - self.y
                self.i += self.Ki * e * step_size
                self.u = self.Kp * e + self.i
                return True
    ''',
    "Lag": '''
        from pythonfmu import Fmi2Causality, Fmi2Slave, Real


        class Lag(Fmi2Slave):
            """T y' = u - y, forward Euler over each communication step."""

            def __init__(self, **kwargs):
                super().__init__(**kwargs)
                self.T = 1.0
                self.u = 0.0
                self.y = 0.0
                self.register_variable(Real("T", causality=Fmi2Causality.parameter, variability="tunable"))
                self.register_variable(Real("u", causality=Fmi2Causality.input))
                self.register_variable(Real("y", causality=Fmi2Causality.output))

            def do_step(self, current_time, step_size):
                self.y += step_size * (self.u - self.y) / self.T
                return True
    ''',
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("pythonfmu")
    out = {}
    for name, src in SOURCES.items():
        (d / f"{name}.py").write_text(textwrap.dedent(src))
        subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", f"{name}.py", "-d", "."],
                       cwd=d, check=True, capture_output=True)
        out[name] = d / f"{name}.fmu"
        assert out[name].exists()
    return out


def cosim_env() -> dict[str, str]:
    libpython = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))
    if not os.path.exists(libpython):
        pytest.fail(f"pythonfmu needs a shared libpython; {libpython} does not exist")
    return dict(os.environ, LD_PRELOAD=libpython, PYTHONHOME=sys.base_prefix)


def run(cosim_bin, cwd: Path, scenario: str, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cosim_bin), "run", scenario, "--no-telemetry", "--quiet", *extra],
                          cwd=cwd, env=cosim_env(), capture_output=True, text=True, timeout=120)


def signals(path: Path) -> list[dict[str, float]]:
    with open(path, newline="") as f:
        return [{k.split(" [")[0]: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


H_NS = 10_000_000  # H in nanoseconds


def t(k: int) -> float:
    """Communication point k as libcosim (and `cosim run`'s Jacobi) counts time: integer
    nanoseconds, converted to seconds at each point; a step is t(k+1) - t(k), not always 0.01."""
    return k * H_NS / 1e9


def loop_solution(steps: int) -> tuple[list[float], list[float]]:
    """y and u at points 0 … N of the Jacobi loop, computed as the FMUs compute them: in step
    k both FMUs step from the outputs of point k (u_0 = y_0 = 0, r = R throughout)."""
    y, u, i = 0.0, 0.0, 0.0
    ys, us = [y], [u]
    for k in range(steps):
        h = t(k + 1) - t(k)
        e = R - y
        i += KI * e * h
        u_next = KP * e + i
        y += h * (u - y) / T
        u = u_next
        ys.append(y)
        us.append(u)
    return ys, us


def check_against_solution(rows, y_col: str, u_col: str):
    # One row per communication point k, holding the outputs at t_k (row 0: after
    # initialisation), exactly the doubles of the solution.
    assert len(rows) == STEPS + 1
    ys, us = loop_solution(STEPS)
    for k in range(STEPS + 1):
        assert rows[k]["time"] == pytest.approx(t(k), abs=1e-12)
        assert rows[k][y_col] == ys[k], k
        assert rows[k][u_col] == us[k], k
    # The PI removes the error: the lag is well on its way to the setpoint.
    assert 0.5 < ys[-1] < 1.2


FMU_BLOCKS = '''
    [[fmu]]
    name = "ctl"
    path = "{PI}"
    parameters = {{ Kp = {KP}, Ki = {KI} }}
    [[fmu]]
    name = "lag"
    path = "{Lag}"
    parameters = {{ T = {T} }}
    [[connection]]
    from = "lag.y"
    to = "ctl.y"
    [[connection]]
    from = "ctl.u"
    to = "lag.u"
'''


def toml(fmus, with_setpoint_fmu: bool) -> str:
    head = f'''
        name = "third_party"
        [run]
        stop_time = {STEPS * H}
        step = {H}
        algorithm = "jacobi"
    '''
    if with_setpoint_fmu:
        ref = f'''
        [[fmu]]
        name = "sp"
        path = "{fmus['Setpoint']}"
        parameters = {{ value = {R} }}
        [[connection]]
        from = "sp.r"
        to = "ctl.r"
        '''
    else:
        ref = f'''
        [[reference]]
        name = "r"
        unit = "1"
        signal = {{ kind = "constant", value = {R} }}
        [[connection]]
        from = "ref.r"
        to = "ctl.r"
        '''
    body = FMU_BLOCKS.format(PI=fmus["PI"], Lag=fmus["Lag"], KP=KP, KI=KI, T=T)
    return textwrap.dedent(head) + textwrap.dedent(ref) + textwrap.dedent(body)


# --- (a) TOML -----------------------------------------------------------------------------------

@pytest.mark.parametrize("with_setpoint_fmu", [False, True], ids=["reference", "setpoint-fmu"])
def test_toml_closed_loop_matches_the_discrete_solution(fmus, cosim_bin, tmp_path, with_setpoint_fmu):
    (tmp_path / "s.toml").write_text(toml(fmus, with_setpoint_fmu))
    proc = run(cosim_bin, tmp_path, "s.toml", "--out", "out")
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr  # PythonFMU's description is valid FMI 2.0
    rows = signals(tmp_path / "out" / "signals.csv")
    check_against_solution(rows, "lag.y", "ctl.u")


def test_gauss_seidel_names_the_loop_pythonfmu_declares(fmus, cosim_bin, tmp_path):
    (tmp_path / "s.toml").write_text(toml(fmus, True).replace('"jacobi"', '"gauss-seidel"'))
    proc = run(cosim_bin, tmp_path, "s.toml", "--out", "out")
    assert proc.returncode != 0
    assert "algebraic loop" in proc.stderr and "lag.y" in proc.stderr, proc.stderr


# --- (b) SSP ------------------------------------------------------------------------------------

def write_ssp(fmus, path: Path) -> Path:
    """The three-FMU system as SSP 1.0 with the OSP annotations libcosim reads."""
    def comp(name, fmu, connectors, params):
        conns = "".join(f'<ssd:Connector name="{n}" kind="{k}"><ssc:Real/></ssd:Connector>'
                        for n, k in connectors)
        ps = "".join(f'<ssv:Parameter name="{n}"><ssv:Real value="{v!r}"/></ssv:Parameter>'
                     for n, v in params.items())
        return (f'<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" '
                f'source="resources/{fmu}.fmu"><ssd:Connectors>{conns}</ssd:Connectors>'
                f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{ps}'
                f'</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
                f'</ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>\n')

    def conn(a, b):
        (ea, ca), (eb, cb) = a.split("."), b.split(".")
        return (f'<ssd:Connection startElement="{ea}" startConnector="{ca}" '
                f'endElement="{eb}" endConnector="{cb}"/>\n')

    ssd = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<ssd:SystemStructureDescription '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
        'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" '
        'version="1.0" name="third_party">\n<ssd:System name="loop">\n<ssd:Elements>\n'
        + comp("sp", "Setpoint", [("r", "output")], {"value": R})
        + comp("ctl", "PI", [("r", "input"), ("y", "input"), ("u", "output")], {"Kp": KP, "Ki": KI})
        + comp("lag", "Lag", [("u", "input"), ("y", "output")], {"T": T})
        + '</ssd:Elements>\n<ssd:Connections>\n'
        + conn("sp.r", "ctl.r") + conn("lag.y", "ctl.y") + conn("ctl.u", "lag.u")
        + '</ssd:Connections>\n</ssd:System>\n'
        f'<ssd:DefaultExperiment startTime="0" stopTime="{STEPS * H!r}"><ssd:Annotations>'
        '<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
        f'<osp:FixedStepAlgorithm baseStepSize="{H!r}"/></osp:Algorithm></ssc:Annotation>'
        '</ssd:Annotations></ssd:DefaultExperiment>\n'
        '</ssd:SystemStructureDescription>\n'
    )
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for name in ["Setpoint", "PI", "Lag"]:
            zf.write(fmus[name], f"resources/{name}.fmu")
    return path


@pytest.fixture(scope="module")
def ssp(fmus, tmp_path_factory) -> Path:
    return write_ssp(fmus, tmp_path_factory.mktemp("ssp") / "third_party.ssp")


def test_fmpy_validates_the_ssd(ssp):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp), validate=True)
    assert [c.name for c in ssd.system.elements] == ["sp", "ctl", "lag"]


def test_libcosim_runs_the_ssp_as_the_discrete_solution(ssp):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp))  # the base step comes from the .ssd
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    assert sorted(slaves) == ["ctl", "lag", "sp"]
    series = CosimObserver.create_time_series(buffer_size=STEPS + 10)
    assert execution.add_observer(observer=series)
    refs = {}
    for slave, var in [("lag", "y"), ("ctl", "u")]:
        (v,) = [v for v in execution.slave_variables(slaves[slave]) if v.name.decode() == var]
        refs[f"{slave}.{var}"] = (slaves[slave], v.reference)
        series.start_time_series(slaves[slave], value_reference=v.reference,
                                 variable_type=CosimVariableType.REAL)
    stop_ns = STEPS * H_NS
    assert execution.simulate_until(target_time=stop_ns)
    got = {}
    for key, (slave, vr) in refs.items():
        times, numbers, values = series.time_series_real_samples(slave, vr, from_step=1,
                                                                 sample_count=STEPS)
        assert list(numbers) == list(range(1, STEPS + 1)) and times[-1] == stop_ns
        got[key] = list(values)
    ys, us = loop_solution(STEPS)
    # Same time points, same binaries, same arithmetic: the same doubles (samples 1 … N).
    assert got["lag.y"] == ys[1:]
    assert got["ctl.u"] == us[1:]


def test_cosim_runs_the_ssp_as_the_toml(fmus, ssp, cosim_bin, tmp_path):
    (tmp_path / "s.toml").write_text(toml(fmus, True))
    proc = run(cosim_bin, tmp_path, "s.toml", "--out", "toml", "--algorithm", "jacobi")
    assert proc.returncode == 0, proc.stderr
    proc = run(cosim_bin, tmp_path, str(ssp), "--out", "ssp", "--algorithm", "jacobi")
    assert proc.returncode == 0, proc.stderr
    toml_rows, ssp_rows = signals(tmp_path / "toml" / "signals.csv"), signals(tmp_path / "ssp" / "signals.csv")
    assert len(ssp_rows) == len(toml_rows)
    for a, b in zip(toml_rows, ssp_rows):
        assert {k: a[k] for k in ("time", "sp.r", "ctl.u", "lag.y")} == \
               {k: b[k] for k in ("time", "sp.r", "ctl.u", "lag.y")}


# --- (c) tolerance ------------------------------------------------------------------------------

def bend(fmu: Path, out: Path, edit) -> Path:
    """A copy of `fmu` whose modelDescription.xml is `edit(xml)`."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            dst.writestr(item, data)
    return out


def remove_model_structure(xml: str) -> str:
    return re.sub(r"\s*<ModelStructure>.*</ModelStructure>", "", xml, flags=re.S)


def run_lag(fmus, cosim_bin, tmp_path, edit) -> subprocess.CompletedProcess:
    fmu = bend(fmus["Lag"], tmp_path / "Bent.fmu", edit)
    (tmp_path / "s.toml").write_text(textwrap.dedent(f'''
        name = "bent"
        [run]
        stop_time = 0.05
        step = {H}
        [[reference]]
        name = "u"
        unit = "1"
        signal = {{ kind = "constant", value = 1.0 }}
        [[fmu]]
        name = "lag"
        path = "{fmu}"
        [[connection]]
        from = "ref.u"
        to = "lag.u"
    '''))
    return run(cosim_bin, tmp_path, "s.toml", "--out", "out")


TOLERATED = {
    "input without start": (
        lambda x: re.sub(r'(name="u".*?)<Real start="0"/>', r"\1<Real/>", x, flags=re.S),
        "'u' has no start value (FMI 2.0 requires one on inputs and parameters); the FMU's own "
        "initial value applies until a connection or parameter sets it"),
    "unknown ScalarVariable attribute": (
        lambda x: x.replace('causality="input"', 'causality="input" vendorFlag="yes"'),
        "<ScalarVariable> attribute 'vendorFlag' is not FMI 2.0 (on 'u'); ignored"),
    "missing ModelStructure": (
        remove_model_structure,
        "has no <ModelStructure> (FMI 2.0 requires one); every output is assumed to depend "
        "directly on every input"),
    "unknown root element": (
        lambda x: x.replace("<ModelVariables>", "<VendorExtras><a/></VendorExtras><ModelVariables>"),
        "<fmiModelDescription> has elements FMI 2.0 does not define (<VendorExtras>); ignored"),
}

#: Standard FMI 2.0, however unusual: no warning at all.
STANDARD = {
    "VendorAnnotations": lambda x: x.replace(
        "<ModelVariables>", '<VendorAnnotations><Tool name="acme"><x y="1"/></Tool></VendorAnnotations><ModelVariables>'),
    "no variableNamingConvention": lambda x: x.replace(' variableNamingConvention="structured"', ""),
    "guid without braces": lambda x: x,  # PythonFMU writes its GUID without braces already
    # A reference is unique per base type in FMI 2.0: a Boolean may share the Real u's.
    "same valueReference, different base types": lambda x: x.replace(
        "</ModelVariables>", '<ScalarVariable name="flag" valueReference="1" causality="local">'
        '<Boolean start="false"/></ScalarVariable></ModelVariables>'),
}

REFUSED = {
    "output without a name": (lambda x: x.replace('name="y" ', ""),
                              "<ScalarVariable> 3 (1-based) lacks the required attribute 'name'"),
    "two settable Reals on one valueReference": (
        lambda x: x.replace('valueReference="1"', 'valueReference="0"'),
        "variables 'T' and 'u' are both settable and share the Real valueReference 0"),
    "no fmiModelDescription root": (
        lambda x: x.replace("<fmiModelDescription", "<modelDescription").replace(
            "</fmiModelDescription>", "</modelDescription>"),
        "the root element is not <fmiModelDescription>"),
    "no CoSimulation": (lambda x: re.sub(r"<CoSimulation[^>]*/>", "", x),
                        "is not a Co-Simulation FMU (no <CoSimulation> element)"),
}


def warnings_of(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("cosim: warning:")]


@pytest.mark.parametrize("case", TOLERATED)
def test_a_bent_fmu_runs_with_one_warning_naming_the_deviation(fmus, cosim_bin, tmp_path, case):
    edit, text = TOLERATED[case]
    proc = run_lag(fmus, cosim_bin, tmp_path, edit)
    assert proc.returncode == 0, proc.stderr
    assert warnings_of(proc.stderr) == [f"cosim: warning: FMU '{tmp_path / 'Bent.fmu'}': {text}"]
    y = [row["lag.y"] for row in signals(tmp_path / "out" / "signals.csv")]
    assert y[0] == pytest.approx(H)  # after step 1: y = h (u - 0) / T with u = 1, T = 1


@pytest.mark.parametrize("case", STANDARD)
def test_unusual_but_standard_runs_without_warning(fmus, cosim_bin, tmp_path, case):
    proc = run_lag(fmus, cosim_bin, tmp_path, STANDARD[case])
    assert proc.returncode == 0, proc.stderr
    assert warnings_of(proc.stderr) == []


@pytest.mark.parametrize("case", REFUSED)
def test_a_broken_fmu_is_refused_with_a_clear_message(fmus, cosim_bin, tmp_path, case):
    edit, text = REFUSED[case]
    proc = run_lag(fmus, cosim_bin, tmp_path, edit)
    assert proc.returncode != 0
    assert "Bent.fmu" in proc.stderr and text in proc.stderr, proc.stderr
