"""The signal-source FMUs `waveform` and `sum` in third-party tools.

The same checks as every controller FMU gets (FMPy's validator, the FMI 2.0 XSD via xmllint,
fmu-manipulation-toolbox, the package layout, libcosim's loader, VARIABLES.md against FMPy's
reading), then simulations with FMPy and libcosim against the expected signals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description

import test_fmu_conformance as conformance
import test_fmu_variables_doc as variables_doc
from test_fmu_common import fmu_path, simulate, simulate_held

SOURCES = ["waveform", "sum"]


@pytest.mark.parametrize("fmu", SOURCES)
def test_fmpy_validate(fmu):
    conformance.test_fmpy_validate(fmu)


@pytest.mark.parametrize("fmu", SOURCES)
def test_xmllint_against_fmi2_xsd(fmu, tmp_path):
    conformance.test_xmllint_against_fmi2_xsd(fmu, tmp_path)


@pytest.mark.parametrize("fmu", SOURCES)
def test_fmutool_check(fmu):
    conformance.test_fmutool_check(fmu)


@pytest.mark.parametrize("fmu", SOURCES)
def test_package_layout_and_binary(fmu, tmp_path):
    conformance.test_package_layout_and_binary(fmu, tmp_path)


@pytest.mark.parametrize("fmu", SOURCES)
def test_libcosimpy_runs_it(fmu):
    conformance.test_libcosimpy_runs_it(fmu)


@pytest.mark.parametrize("fmu", SOURCES)
def test_variables_reference_matches_fmpy(fmu):
    variables_doc.test_reference_matches_fmpy(fmu)


def test_interfaces():
    waveform = {v.name: v for v in read_model_description(str(fmu_path("waveform"))).modelVariables}
    assert [v.name for v in waveform.values() if v.causality == "output"] == ["y"]
    assert not [v for v in waveform.values() if v.causality == "input"]
    assert (waveform["kind"].type, waveform["kind"].variability) == ("Integer", "fixed")
    assert waveform["limited"].type == "Boolean"
    assert (waveform["time"].unit, waveform["frequency"].unit, waveform["y"].unit) == ("s", "Hz", "1")
    md = read_model_description(str(fmu_path("sum")))
    out = md.outputs[0]
    assert out.variable.name == "y"
    assert sorted(v.name for v in out.dependencies) == ["a", "b"]


def run_waveform(start_values: dict, stop: float = 1.0, h: float = 0.1):
    result, messages = simulate(
        "waveform", start_time=0.0, stop_time=stop, step_size=h, output_interval=h,
        start_values=start_values, output=["y"],
    )
    assert not [m for m in messages if "rror" in m], messages
    return result


def test_fmpy_step():
    # FMPy steps to t_k = k h, each step h_k = t_k - t_{k-1}: the FMU's time t_{k-1} + h_k is
    # t_k exactly, so the row at 0.5 s is the step's final value (jumps are closed on the right).
    result = run_waveform({"kind": 1, "time": 0.5, "initial": -1.0, "final": 2.0})
    t = result["time"]
    assert len(t) == 11 and t[5] == 0.5
    np.testing.assert_array_equal(result["y"], np.where(t >= 0.5, 2.0, -1.0))


def test_fmpy_defaults_are_a_unit_step_at_one_second():
    result = run_waveform({}, stop=2.0)
    t = result["time"]
    np.testing.assert_array_equal(result["y"], np.where(t >= 1.0, 1.0, 0.0))


def test_fmpy_pulse_sine_ramp_constant():
    pulse = run_waveform({"kind": 2, "time": 0.25, "duration": 0.5, "amplitude": 3.0}, h=0.125)
    t = pulse["time"]
    np.testing.assert_array_equal(pulse["y"], np.where((t >= 0.25) & (t < 0.75), 3.0, 0.0))

    sine = run_waveform({"kind": 3, "time": 0.2, "amplitude": 1.5, "frequency": 2.0,
                         "phase": 0.3, "offset": 0.1}, h=0.01)
    t = sine["time"]
    expected = np.where(t >= 0.2, 0.1 + 1.5 * np.sin(2 * math.pi * 2.0 * (t - 0.2) + 0.3), 0.1)
    np.testing.assert_allclose(sine["y"], expected, rtol=0, atol=1e-14)

    ramp = run_waveform({"kind": 4, "time": 0.25, "slope": 2.0, "limited": True, "final": 1.0},
                        h=0.125)
    t = ramp["time"]
    np.testing.assert_array_equal(ramp["y"], np.clip(2.0 * (t - 0.25), 0.0, 1.0))

    constant = run_waveform({"kind": 0, "value": -0.7})
    np.testing.assert_array_equal(constant["y"], np.full(11, -0.7))


def test_fmpy_sum():
    h = 0.01
    a = np.linspace(0.0, 1.0, 50)
    b = np.where(np.arange(50) >= 20, 0.3, 0.0)  # an input disturbance from the 20th step
    result = simulate_held("sum", h, {"a": a, "b": b}, ["y"], start_values={"ka": 2.0, "kb": -0.5})
    y = 2.0 * a + -0.5 * b
    # Row 0 is the output at the start; row k + 1 follows the inputs held over step k.
    np.testing.assert_array_equal(result["y"], np.concatenate([[y[0]], y]))


def test_libcosim_waveform_disturbs_through_sum():
    """waveform.y -> sum.b on top of a constant sum.a, in libcosim's fixed-step master."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    def vr(fmu, name):
        return next(v.valueReference for v in read_model_description(str(fmu_path(fmu))).modelVariables
                    if v.name == name)

    execution = CosimExecution.from_step_size(step_size=10_000_000)  # 10 ms
    w = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_path("waveform")), instance_name="w"))
    s = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_path("sum")), instance_name="s"))
    # Returns the C status, 0 on success.
    assert execution.connect_real_variables(w, vr("waveform", "y"), s, vr("sum", "b")) == 0
    assert execution.integer_initial_value(w, vr("waveform", "kind"), 1)
    assert execution.real_initial_value(w, vr("waveform", "time"), 0.5)
    assert execution.real_initial_value(w, vr("waveform", "final"), 0.3)
    assert execution.real_initial_value(s, vr("sum", "a"), 1.0)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer)
    assert execution.simulate_until(target_time=400_000_000)
    assert observer.last_real_values(s, [vr("sum", "y")]) == [1.0]
    assert execution.simulate_until(target_time=1_000_000_000)
    assert observer.last_real_values(w, [vr("waveform", "y")]) == [0.3]
    assert observer.last_real_values(s, [vr("sum", "y")]) == [1.3]
