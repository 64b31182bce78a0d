"""Generate models/beam.xml, the cantilever smart beam of paper 003, and print its modal check.

Why generated: the beam is a chain of rigid segments whose hinge stiffness, damping, spring
reference (gravity pre-bend) and sensor tendon coefficients all follow from a few physical
parameters; writing them by hand would hide that. Edit the parameters here and re-run:

    .venv/bin/python models/make_beam.py          (mujoco==3.17.0, numpy)

Choices (models/README.md has the full table):
- GFRP laminate, E = 20 GPa, rho = 1900 kg/m^3 (the magnets are hot-pressed into the beam's
  surface, which suits a composite; bare aluminium would need ~190 g magnets for 15 Hz).
- N = 6 hinges of stiffness k = E I / l_seg (l_seg = L / N) at the mid-points (j - 1/2) l_seg of
  N equal beam elements (the "rigid finite element" lumping: each hinge carries the curvature of
  one element, so the first half element is part of the clamp and the last one is a half-length
  free segment). Hinges at the element ends instead would put a spring of only E I / l_seg at
  the clamp and make mode 1 ~35 % low at N = 6. The magnet mass is solved so that the first mode
  is exactly omega_n = 95 rad/s, the paper's identified value (the paper rounds it to 15 Hz).
- Stiffness-proportional damping c = beta k, beta = 2 zeta1 / omega1: mode 1 then has exactly
  the paper's zeta1 = 1.14 / (2 * 95).
"""

from pathlib import Path

import mujoco
import numpy as np
from scipy.linalg import eigh
from scipy.optimize import brentq

HERE = Path(__file__).resolve().parent

L, WIDTH, THICK = 0.240, 0.040, 0.003  # m (paper 003)
E, RHO = 20e9, 1900.0  # GFRP laminate (assumption)
N_SEG = 6
OMEGA1 = 95.0  # rad/s, from the paper's 9025 = 95^2
ZETA1 = 1.14 / (2 * 95.0)
X_MAG1, X_MAG2 = 0.08, 0.22  # m from the clamp: coil 1 near the clamp, coil 2 near the tip
COIL_GAIN = 0.1  # N per V of coil command (assumption: 1 N at the 10 V full command)
U_MAX = 10.0  # V, NI 9263 output range
TIMESTEP = 1e-4  # s: the stiffest segment mode is ~1 kHz; 0.1 ms keeps semi-implicit Euler exact enough
G = 9.81


def segment_inertial(l):
    m = RHO * WIDTH * THICK * l
    ixx = m * (WIDTH**2 + THICK**2) / 12  # about the beam axis
    iyy = m * (l**2 + THICK**2) / 12  # bending (about the hinge axis)
    izz = m * (l**2 + WIDTH**2) / 12
    return m, (ixx, iyy, izz)


def hinge_x(j, l):
    """Position of hinge j (0-based) along the beam."""
    return (j + 0.5) * l


def magnet_segment(x, l, n_seg):
    """Segment index and local position (from its hinge) of a point x along the beam; a point on
    a hinge belongs to the segment that starts there."""
    i = int(np.floor(x / l - 0.5 + 1e-9))
    i = min(max(i, 0), n_seg - 1)
    return i, x - hinge_x(i, l)


def build_xml(m_mag, hall_gain, springref=None, n_seg=N_SEG):
    l = L / n_seg
    ei = E * WIDTH * THICK**3 / 12
    k = ei / l
    beta = 2 * ZETA1 / OMEGA1
    springref = springref if springref is not None else [0.0] * n_seg
    mags = {}
    for name, x in (("magnet1", X_MAG1), ("magnet2", X_MAG2)):
        i, xl = magnet_segment(x, l, n_seg)
        mags.setdefault(i, []).append((name, xl))

    def tendon_coefs(x):
        # small-angle displacement at x: sum over hinges j upstream of x of (x - x_j) q_j
        return [(j, x - hinge_x(j, l)) for j in range(n_seg) if hinge_x(j, l) < x - 1e-12]

    lines = []
    indent = "    "
    for i in range(n_seg):
        pad = indent * (i + 2)
        pos = f"{hinge_x(0, l):.6g} 0 0" if i == 0 else f"{l:.6g} 0 0"
        seg_len = l if i < n_seg - 1 else L - hinge_x(i, l)
        m_seg, inertia = segment_inertial(seg_len)
        lines.append(f'{pad}<body name="seg{i + 1}" pos="{pos}">')
        lines.append(
            f'{pad}  <joint name="h{i + 1}" type="hinge" axis="0 -1 0" stiffness="{k:.8g}" '
            f'damping="{beta * k:.8g}" springref="{springref[i]:.10g}"/>'
        )
        lines.append(
            f'{pad}  <inertial pos="{seg_len / 2:.6g} 0 0" mass="{m_seg:.8g}" '
            f'diaginertia="{inertia[0]:.6g} {inertia[1]:.6g} {inertia[2]:.6g}"/>'
        )
        lines.append(
            f'{pad}  <geom type="box" pos="{seg_len / 2:.6g} 0 0" size="{seg_len / 2:.6g} {WIDTH / 2} {THICK / 2}"/>'
        )
        for name, xl in mags.get(i, []):
            lines.append(f'{pad}  <body name="{name}" pos="{xl:.6g} 0 {THICK / 2}">')
            lines.append(
                f'{pad}    <inertial pos="0 0 0" mass="{m_mag:.8g}" diaginertia="1e-7 1e-7 1e-7"/>'
            )
            lines.append(f'{pad}    <geom type="cylinder" size="0.008 0.003" rgba="0.2 0.2 0.2 1"/>')
            lines.append(f'{pad}    <site name="{name}" pos="0 0 0" size="0.002"/>')
            lines.append(f"{pad}  </body>")
        if i == n_seg - 1:
            lines.append(f'{pad}  <site name="tip" pos="{seg_len:.6g} 0 0" size="0.002"/>')
    for i in reversed(range(n_seg)):
        lines.append(f"{indent * (i + 2)}</body>")
    body = "\n".join(lines)

    def fixed(name, x, gain):
        joints = "\n".join(
            f'      <joint joint="h{j + 1}" coef="{gain * d:.10g}"/>' for j, d in tendon_coefs(x)
        )
        return f'    <fixed name="{name}">\n{joints}\n    </fixed>'

    tendons = "\n".join(
        [
            fixed("hall_t", X_MAG2, hall_gain),
            fixed("hall1_t", X_MAG1, hall_gain),
            fixed("tip_t", L, 1.0),
        ]
    )
    return f"""<!--
  GENERATED by models/make_beam.py: edit the parameters there and re-run, do not edit by hand.

  Cantilever smart beam of paper 003 (Birs et al., "A comparison between integer and fractional
  order PD^mu controllers for vibration suppression"): 240 x 40 x 3 mm, clamped at x = 0, bending
  in the xz plane (z up). A chain of {n_seg} rigid segments joined by hinges of stiffness
  k = E I / l_seg = {k:.6g} N m/rad with stiffness-proportional damping beta k, beta = {beta:.6g} s.
  Material: GFRP laminate, E = {E / 1e9:g} GPa, rho = {RHO:g} kg/m^3 (assumption, see README).
  Two magnets of {m_mag * 1e3:.2f} g (solved so that mode 1 is {OMEGA1:g} rad/s) at x = {X_MAG1}
  and {X_MAG2} m; the coils above them can only ATTRACT: coil commands are clamped to
  [0, {U_MAX:g}] V by ctrlrange, so a negative command gives no force (force = max(0, u),
  saturated), and each coil pulls its magnet up with {COIL_GAIN} N/V (assumption).
  The springref of each hinge pre-bends the stress-free beam so that under gravity the nominal
  beam rests straight (outputs 0 at rest).

  Outputs: `hall` is the Hall sensor facing magnet 2 (near the free end), `hall1` the one facing
  magnet 1 (collocated with coil 1), both {hall_gain:.6g} V per m of deflection, a gain chosen so
  that coil 1 -> hall matches the paper's identified 1.245 / (s^2 + 1.14 s + 9025) (V -> V);
  `tip` is the tip deflection in m. All three are small-angle (linear) combinations of the
  hinge angles via fixed tendons.
-->
<mujoco model="smart_beam">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP:g}" integrator="implicitfast" gravity="0 0 -{G}"/>

  <custom>
    <numeric name="plant:comm_step" data="0.001"/>
    <text name="unit:coil1" data="V"/>
    <text name="desc:coil1" data="coil 1 (control, near the clamp) command; attract only, clamped to [0, {U_MAX:g}] V"/>
    <text name="unit:coil2" data="V"/>
    <text name="desc:coil2" data="coil 2 (disturbance, near the tip) command; attract only, clamped to [0, {U_MAX:g}] V"/>
    <text name="unit:hall" data="V"/>
    <text name="desc:hall" data="Hall sensor at magnet 2 (x = {X_MAG2} m), deflection up times {hall_gain:.6g} V/m"/>
    <text name="unit:hall1" data="V"/>
    <text name="desc:hall1" data="Hall sensor at magnet 1 (x = {X_MAG1} m, collocated with coil 1), {hall_gain:.6g} V/m"/>
    <text name="unit:tip" data="m"/>
    <text name="desc:tip" data="tip deflection (x = {L} m), up positive"/>
  </custom>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.3 0.6 0.3 1"/>
  </default>

  <worldbody>
    <light pos="0.1 0 1" dir="0 0 -1"/>
    <geom name="clamp" type="box" pos="-0.02 0 0" size="0.02 0.03 0.02" rgba="0.4 0.4 0.4 1"/>
{body}
  </worldbody>

  <tendon>
{tendons}
  </tendon>

  <actuator>
    <general name="coil1" site="magnet1" gear="0 0 1 0 0 0" ctrlrange="0 {U_MAX:g}" gainprm="{COIL_GAIN}"/>
    <general name="coil2" site="magnet2" gear="0 0 1 0 0 0" ctrlrange="0 {U_MAX:g}" gainprm="{COIL_GAIN}"/>
  </actuator>

  <sensor>
    <tendonpos name="hall" tendon="hall_t"/>
    <tendonpos name="hall1" tendon="hall1_t"/>
    <tendonpos name="tip" tendon="tip_t"/>
  </sensor>
</mujoco>
"""


def modes(xml):
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    mm = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mm)
    k = np.diag(m.jnt_stiffness)
    w2, phi = eigh(k, mm)
    return np.sqrt(w2), phi, m, d


def main():
    m_mag = brentq(lambda mm: modes(build_xml(mm, 1.0))[0][0] - OMEGA1, 1e-3, 0.5, xtol=1e-12)
    w, phi, m, d = modes(build_xml(m_mag, 1.0))
    # Mode-1 residue coil1 force -> hall deflection: phi(hall) phi(coil) / (phi' M phi).
    j_hall = np.zeros(m.nv)
    j_coil = np.zeros(m.nv)
    l = L / N_SEG
    for j in range(N_SEG):
        j_hall[j] = max(X_MAG2 - hinge_x(j, l), 0.0)
        j_coil[j] = max(X_MAG1 - hinge_x(j, l), 0.0)
    p = phi[:, 0]
    mm = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mm)
    residue = (j_hall @ p) * (j_coil @ p) / (p @ mm @ p)  # m per N
    hall_gain = 1.245 / (COIL_GAIN * residue)
    # Gravity pre-bend: k (q_ref) = qfrc_bias at q = 0 so the straight beam is in equilibrium.
    springref = (d.qfrc_bias / m.jnt_stiffness).tolist()
    xml = build_xml(m_mag, hall_gain, springref)
    (HERE / "beam.xml").write_text(xml)
    w_fine = modes(build_xml(m_mag, 1.0, n_seg=96))[0]
    print(f"magnet mass {m_mag * 1e3:.3f} g, hall gain {hall_gain:.6g} V/m, mode-1 residue {residue:.6g} m/N")
    print(f"modes N={N_SEG}: " + ", ".join(f"{x / 2 / np.pi:.3f}" for x in w[:3]) + " Hz")
    print(f"modes N=96: " + ", ".join(f"{x / 2 / np.pi:.3f}" for x in w_fine[:3]) + " Hz")
    print(f"zeta1 {ZETA1:.6f}, zeta2 {ZETA1 * w[1] / w[0]:.4f}, springref {springref}")


if __name__ == "__main__":
    main()
