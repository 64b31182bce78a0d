"""Our FMI 2.0 importer (`cosim run`) drives an FMU no one here wrote: one built by pythonfmu.

pythonfmu's binary expects the Python runtime to be in the host process already (it is made for
Python masters such as FMPy), so the test preloads libpython for the `cosim` process."""
import csv
import os
import subprocess
import sys
import sysconfig
import textwrap

import pytest

from conftest import ROOT

SLAVE = textwrap.dedent('''
    from pythonfmu import Fmi2Causality, Fmi2Slave, Real


    class Gain(Fmi2Slave):
        """y = k*u at every step, and iu = the integral of u."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.k = 2.0
            self.u = 0.0
            self.y = 0.0
            self.iu = 0.0
            self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability="tunable"))
            self.register_variable(Real("u", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))
            self.register_variable(Real("iu", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.iu += self.u * step_size
            self.y = self.k * self.u
            return True
''')


def test_cosim_runs_a_pythonfmu_fmu(tmp_path, cosim_bin):
    (tmp_path / "Gain.py").write_text(SLAVE)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "Gain.py", "-d", "."], cwd=tmp_path, check=True)
    assert (tmp_path / "Gain.fmu").exists()
    (tmp_path / "s.toml").write_text(textwrap.dedent(f'''
        name = "pythonfmu"
        [run]
        stop_time = 1.0
        step = 0.01
        [plant]
        model = "{ROOT / 'models' / 'crane3d.xml'}"
        [[controller]]
        name = "gain"
        fmu = "Gain.fmu"
        parameters = {{ k = 3.0 }}
        inputs = {{ u = "ref.c" }}
        outputs = {{ y = "plant.ux" }}
        [[reference]]
        name = "c"
        unit = "1"
        signal = {{ kind = "constant", value = 0.1 }}
    '''))
    libpython = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))
    if not os.path.exists(libpython):
        pytest.fail(f"pythonfmu needs a shared libpython; {libpython} does not exist")
    env = dict(os.environ, LD_PRELOAD=libpython, PYTHONHOME=sys.base_prefix)
    proc = subprocess.run([str(cosim_bin), "run", "s.toml", "--no-telemetry", "--quiet", "--out", "out"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    with open(tmp_path / "out" / "signals.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 101
    # The parameter reached the FMU (y = 3·0.1), its output drove the plant input, and the
    # integral after k steps of 10 ms is 0.1·0.01·(k + 1) (outputs are read after DoStep).
    for k, row in enumerate(rows[:-1]):
        assert float(row["gain.y []"]) == pytest.approx(0.3, rel=1e-15)
        assert float(row["plant.ux [1]"]) == float(row["gain.y []"])
        assert float(row["gain.iu []"]) == pytest.approx(0.001 * (k + 1), rel=1e-12)
    # The crane moved under the constant 0.3 PWM.
    assert float(rows[-1]["plant.x [m]"]) > 0.01
