<!--
  NeuroArm, first three joints, torque input (paper 001: Mandic et al., "Robust PID control for
  robot manipulators with parametric uncertainties"): the control input is the joint torque, no
  motor dynamics, no friction. The links (neuroarm_links.xml) are the NOMINAL model whose
  parameters the computed-torque controller uses (models/README.md, "NeuroArm nominal links");
  the paper's uncertain plant is obtained without editing this file by the plant API's mass
  perturbations (links 1.1 / 1.2 / 1.3 x).

  Torques are not limited (the paper gives no limit): no ctrlrange.
  RK4 at 1 ms, communication step 1 ms.
-->
<mujoco model="neuroarm_torque">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>

  <custom>
    <numeric name="plant:comm_step" data="0.001"/>

    <text name="unit:tau1" data="N*m"/>
    <text name="desc:tau1" data="joint 1 (base yaw) torque, unlimited"/>
    <text name="unit:tau2" data="N*m"/>
    <text name="desc:tau2" data="joint 2 (shoulder) torque, unlimited"/>
    <text name="unit:tau3" data="N*m"/>
    <text name="desc:tau3" data="joint 3 (elbow) torque, unlimited"/>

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
  </custom>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" contype="0" conaffinity="0"/>
  </worldbody>
  <include file="neuroarm_links.xml"/>

  <actuator>
    <motor name="tau1" joint="q1"/>
    <motor name="tau2" joint="q2"/>
    <motor name="tau3" joint="q3"/>
  </actuator>

  <sensor>
    <jointpos name="q1" joint="q1"/>
    <jointpos name="q2" joint="q2"/>
    <jointpos name="q3" joint="q3"/>
    <jointvel name="dq1" joint="q1"/>
    <jointvel name="dq2" joint="q2"/>
    <jointvel name="dq3" joint="q3"/>
  </sensor>
</mujoco>
