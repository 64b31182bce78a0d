<!--
  NeuroArm links shared by neuroarm.xml (voltage input, paper 000) and neuroarm_torque.xml (torque
  input, paper 001). Included at the top level of <mujoco> (MuJoCo merges repeated sections): it
  adds its bodies to the world and brings its own default class.

  The geoms are visual only (class "neuroarm_visual": contype = conaffinity = 0), as for every
  model here (models/README.md). The links' capsules overlap at the joints and touch the base
  when the arm folds; with collisions on, those contacts would add forces the papers' rigid-body
  models (eq. 10 of paper 001) do not have.

  Only the first three revolute joints move: base yaw q1 (about +z), shoulder pitch q2 and elbow
  pitch q3 (about -y, so positive angles lift the arm). Joints 4-7 (wrist, gripper) are held at 0
  in both papers: the wrist and gripper are one rigid body welded to the forearm.

  No public link data exists: every length, mass and inertia below is an ASSUMPTION (plausible
  values for a 3 kg desktop arm), listed in models/README.md. Links are uniform rods: centre of
  mass at mid-length, transverse inertia m L^2 / 12, axial inertia m r^2 / 2 (r = 20 mm).
  At q = 0 the upper arm and forearm point horizontally along +x.
-->
<mujoco>
  <default>
    <default class="neuroarm_visual">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0" childclass="neuroarm_visual">
      <geom type="cylinder" size="0.08 0.02" pos="0 0 0.02" rgba="0.3 0.3 0.3 1"/>

      <!-- Turntable and shoulder housing: 1.5 kg cylinder r 50 mm, 0.30 m high. -->
      <body name="link1" pos="0 0 0.04">
        <joint name="q1" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0.15" mass="1.5" diaginertia="0.012188 0.012188 0.001875"/>
        <geom type="cylinder" size="0.05 0.15" pos="0 0 0.15" rgba="0.5 0.5 0.6 1"/>

        <!-- Upper arm: 0.25 m, 1.2 kg; shoulder axis 0.30 m above the turntable. -->
        <body name="link2" pos="0 0 0.30">
          <joint name="q2" type="hinge" axis="0 -1 0"/>
          <inertial pos="0.125 0 0" mass="1.2" diaginertia="0.00024 0.00625 0.00625"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.02" rgba="0.8 0.4 0.2 1"/>

          <!-- Forearm: 0.22 m, 0.8 kg. -->
          <body name="link3" pos="0.25 0 0">
            <joint name="q3" type="hinge" axis="0 -1 0"/>
            <inertial pos="0.11 0 0" mass="0.8" diaginertia="0.00016 0.0032267 0.0032267"/>
            <geom type="capsule" fromto="0 0 0 0.22 0 0" size="0.018" rgba="0.2 0.6 0.8 1"/>

            <!-- Wrist + gripper, joints 4-7 held at 0: 0.12 m, 0.5 kg, rigid with the forearm. -->
            <body name="wrist" pos="0.22 0 0">
              <inertial pos="0.06 0 0" mass="0.5" diaginertia="0.0001 0.0006 0.0006"/>
              <geom type="capsule" fromto="0 0 0 0.12 0 0" size="0.015" rgba="0.6 0.6 0.2 1"/>
              <site name="tool" pos="0.12 0 0" size="0.005"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
