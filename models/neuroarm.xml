<!--
  NeuroArm, first three joints, voltage-driven Maxon RE 36 motors through 230:1 gears (paper 000:
  Mandic et al., "Robust control of robot manipulators using fractional order lag compensator").

  Each motor is a MuJoCo `general` actuator that is the DC motor model of paper 000 exactly
  (armature inductance neglected, as in its eq. 13): at the motor shaft
      torque = (km / r) u - (km ke / r) omega_m,      omega_m = N dq/dt,
  i.e. gainprm = km/r and biasprm = "0 0 -km*ke/r" with gear N = 230, and the rotor inertia jm as
  the actuator armature (MuJoCo reflects it as N^2 jm on the joint). Free of gravity and link
  inertia, voltage -> motor angle is then exactly 22.515 / (s (0.0056409 s + 1)) (eq. 13).

  RE 36 data sheet (70 W, via paper 000): jm = 65.2 g cm^2, r = 1.71 ohm, km = 44.5 mN m/A,
  ke = 215 rpm/V -> 1/ke = 60 / (2 pi 215) = 0.0444136 V s/rad.
    km / r        = 0.0445 / 1.71               = 0.0260234 N m / V
    km * ke / r   = 0.0445 * 0.0444136 / 1.71   = 0.00115578 N m s / rad
  Voltage limit +-24 V: an ASSUMPTION (the paper gives none; a common RE 36 winding's nominal).
  No motor or joint friction (eq. 13 has none).

  RK4 at 1 ms: the electrical-mechanical time constant is 5.6 ms; semi-implicit Euler at this
  step would bias it by ~9 %, RK4 by < 1e-5.
-->
<mujoco model="neuroarm_voltage">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>

  <custom>
    <numeric name="plant:comm_step" data="0.001"/>

    <text name="unit:u1" data="V"/>
    <text name="desc:u1" data="motor 1 (base yaw) armature voltage; clamped to [-24, 24] V"/>
    <text name="unit:u2" data="V"/>
    <text name="desc:u2" data="motor 2 (shoulder) armature voltage; clamped to [-24, 24] V"/>
    <text name="unit:u3" data="V"/>
    <text name="desc:u3" data="motor 3 (elbow) armature voltage; clamped to [-24, 24] V"/>

    <text name="unit:q1" data="rad"/>
    <text name="desc:q1" data="base yaw joint angle"/>
    <text name="unit:q2" data="rad"/>
    <text name="desc:q2" data="shoulder pitch joint angle (0 = upper arm horizontal, + lifts)"/>
    <text name="unit:q3" data="rad"/>
    <text name="desc:q3" data="elbow pitch joint angle relative to the upper arm"/>
    <text name="unit:dq1" data="rad/s"/>
    <text name="desc:dq1" data="base yaw joint velocity"/>
    <text name="unit:dq2" data="rad/s"/>
    <text name="desc:dq2" data="shoulder joint velocity"/>
    <text name="unit:dq3" data="rad/s"/>
    <text name="desc:dq3" data="elbow joint velocity"/>
    <text name="unit:theta_m1" data="rad"/>
    <text name="desc:theta_m1" data="motor 1 shaft angle, 230 q1 (the controlled variable of paper 000)"/>
    <text name="unit:theta_m2" data="rad"/>
    <text name="desc:theta_m2" data="motor 2 shaft angle, 230 q2"/>
    <text name="unit:theta_m3" data="rad"/>
    <text name="desc:theta_m3" data="motor 3 shaft angle, 230 q3"/>
    <text name="unit:tau_m1" data="N*m"/>
    <text name="desc:tau_m1" data="motor 1 shaft torque km*i; armature current = tau_m1 / 0.0445 A"/>
    <text name="unit:tau_m2" data="N*m"/>
    <text name="desc:tau_m2" data="motor 2 shaft torque km*i; armature current = tau_m2 / 0.0445 A"/>
    <text name="unit:tau_m3" data="N*m"/>
    <text name="desc:tau_m3" data="motor 3 shaft torque km*i; armature current = tau_m3 / 0.0445 A"/>
  </custom>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" contype="0" conaffinity="0"/>
  </worldbody>
  <include file="neuroarm_links.xml"/>

  <default>
    <general gear="230" ctrlrange="-24 24" biastype="affine" gainprm="0.0260234"
             biasprm="0 0 -0.00115578" armature="6.52e-6"/>
  </default>

  <actuator>
    <general name="u1" joint="q1"/>
    <general name="u2" joint="q2"/>
    <general name="u3" joint="q3"/>
  </actuator>

  <sensor>
    <jointpos name="q1" joint="q1"/>
    <jointpos name="q2" joint="q2"/>
    <jointpos name="q3" joint="q3"/>
    <jointvel name="dq1" joint="q1"/>
    <jointvel name="dq2" joint="q2"/>
    <jointvel name="dq3" joint="q3"/>
    <actuatorpos name="theta_m1" actuator="u1"/>
    <actuatorpos name="theta_m2" actuator="u2"/>
    <actuatorpos name="theta_m3" actuator="u3"/>
    <actuatorfrc name="tau_m1" actuator="u1"/>
    <actuatorfrc name="tau_m2" actuator="u2"/>
    <actuatorfrc name="tau_m3" actuator="u3"/>
  </sensor>
</mujoco>
