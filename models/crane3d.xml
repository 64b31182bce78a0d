<!--
  Inteco 3D crane (paper 002: Buljevic et al., "Examples of robust controller design").

  Axes follow the Inteco manual and the paper: x is the rail travel (the rail carries the cart),
  y is the cart moving along the rail, z is the lift line. The payload hangs on the line and swings
  in two angles defined as in Inteco's model: payload position relative to the cart pivot is
      (l sin(alpha) sin(beta),  l cos(alpha),  -l sin(alpha) cos(beta)),
  so alpha = pi/2 and beta = 0 when the payload hangs at rest.

  Drives: each horizontal axis is a DC motor behind a PWM stage, modelled as the force
  a*u - b*v (u in [-1, 1]) with the drive's reflected rotor inertia as joint armature. b is the
  published Inteco friction coefficient; a and the armature are calibrated so that the paper's
  own identification experiment run on this model returns Table 1 (see models/README.md and
  models/calibrate_crane.py). The lift axis is not used in the paper: it is modelled as a stiff
  line-speed servo that holds the line still at uz = 0 (assumption, see README).

  Signals: inputs are the actuators, outputs are the sensors, both in file order. Every signal's
  unit and description is declared below in <custom> as text "unit:NAME" and "desc:NAME"; the
  plant API refuses a model that leaves one out. "plant:comm_step" is the default communication
  step in seconds.
-->
<mujoco model="inteco_crane3d">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms step, implicitfast: the drive damping b/(m+armature) and the lift servo are integrated
       implicitly in velocity, which keeps the stiff lift servo stable at this step. -->
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <custom>
    <numeric name="plant:comm_step" data="0.01"/>

    <text name="unit:ux" data="1"/>
    <text name="desc:ux" data="x (rail) drive PWM command; clamped to [-1, 1] by MuJoCo ctrlrange"/>
    <text name="unit:uy" data="1"/>
    <text name="desc:uy" data="y (cart) drive PWM command; clamped to [-1, 1] by MuJoCo ctrlrange"/>
    <text name="unit:uz" data="1"/>
    <text name="desc:uz" data="lift PWM command; line speed 0.1 m/s per unit, line held still at 0; clamped to [-1, 1]"/>

    <text name="unit:x" data="m"/>
    <text name="desc:x" data="rail position along x (rail travel)"/>
    <text name="unit:y" data="m"/>
    <text name="desc:y" data="cart position along the rail, y"/>
    <text name="unit:l" data="m"/>
    <text name="desc:l" data="lift-line length, cart pivot to payload hook"/>
    <text name="unit:alpha" data="rad"/>
    <text name="desc:alpha" data="Inteco alpha: angle between the +y axis and the line, pi/2 at rest"/>
    <text name="unit:beta" data="rad"/>
    <text name="desc:beta" data="Inteco beta: angle between -z and the line's projection on the xz plane, 0 at rest"/>
    <text name="unit:xdot" data="m/s"/>
    <text name="desc:xdot" data="rail velocity along x"/>
    <text name="unit:ydot" data="m/s"/>
    <text name="desc:ydot" data="cart velocity along y"/>
    <text name="unit:alphadot" data="rad/s"/>
    <text name="desc:alphadot" data="rate of alpha"/>
    <text name="unit:betadot" data="rad/s"/>
    <text name="desc:betadot" data="rate of beta"/>
  </custom>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
  </default>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" rgba="0.9 0.9 0.9 1"/>
    <!-- Guide of the x travel (visual only): the frame top at z = 1 m. -->
    <geom name="x_guide_left" type="box" pos="0 -0.5 1.0" size="0.5 0.01 0.01"/>
    <geom name="x_guide_right" type="box" pos="0 0.5 1.0" size="0.5 0.01 0.01"/>

    <!-- Rail: 2.200 kg (published Inteco value), travels along x. Joint range +-0.4 m is an
         assumption for the frame size; the identification experiment stays inside +-0.3 m. -->
    <body name="rail" pos="0 0 1.0">
      <joint name="x" type="slide" axis="1 0 0" range="-0.4 0.4" armature="14.451"/>
      <inertial pos="0 0 0" mass="2.200" diaginertia="0.184 0.001 0.184"/>
      <geom type="box" size="0.02 0.5 0.015" rgba="0.3 0.3 0.8 1"/>

      <!-- Cart: 1.155 kg (published Inteco value), moves along the rail in y. -->
      <body name="cart" pos="0 0 -0.03">
        <joint name="y" type="slide" axis="0 1 0" range="-0.4 0.4" armature="6.257"/>
        <inertial pos="0 0 0" mass="1.155" diaginertia="0.002 0.002 0.003"/>
        <geom type="box" size="0.05 0.05 0.015" rgba="0.8 0.3 0.3 1"/>
        <site name="pivot" pos="0 0 -0.02" size="0.005"/>

        <!-- The line frame at the pivot. beta first (about -y), then alpha (about -x, in the
             beta-rotated frame) reproduces Inteco's angle definitions exactly; ref = pi/2 makes
             qpos(alpha) equal Inteco's alpha. Swing damping is not published: none is modelled
             (the payload loses energy only through the drives' friction). -->
        <body name="line" pos="0 0 -0.02">
          <joint name="beta" type="hinge" axis="0 -1 0"/>
          <joint name="alpha" type="hinge" axis="-1 0 0" ref="1.5707963267948966"/>
          <!-- Line and hook: 10 g (assumption; keeps the swing bodies physical). -->
          <inertial pos="0 0 -0.25" mass="0.01" diaginertia="2e-4 2e-4 1e-6"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.002" rgba="0.1 0.1 0.1 1"/>

          <!-- Payload: 1.000 kg (published Inteco value) steel cylinder, 60 mm high, 26 mm
               radius (assumed shape), hook at l = 0.5 m below the pivot, centre 30 mm further
               down. The physical-pendulum frequency is then 0.684 Hz at l = 0.5 m. -->
          <body name="payload" pos="0 0 -0.5">
            <!-- Line length change. The lift servo (below) holds it; range keeps l in [0.1, 0.9] m. -->
            <joint name="lift" type="slide" axis="0 0 -1" range="-0.4 0.4"/>
            <inertial pos="0 0 -0.03" mass="1.000" diaginertia="4.69e-4 4.69e-4 3.38e-4"/>
            <geom type="cylinder" pos="0 0 -0.03" size="0.026 0.03" rgba="0.8 0.7 0.2 1"/>
            <site name="hook" pos="0 0 0" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Straight line from pivot to hook: its length is the line length l. -->
    <spatial name="line_length">
      <site site="pivot"/>
      <site site="hook"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- DC drive: force = a*u - b*v. a = gainprm, -b = biasprm[2]. b: published Inteco friction
         coefficients (100 and 82 N s/m); a: calibrated (K = a/b). -->
    <general name="ux" joint="x" ctrlrange="-1 1" biastype="affine" gainprm="30.7505" biasprm="0 0 -100"/>
    <general name="uy" joint="y" ctrlrange="-1 1" biastype="affine" gainprm="26.0437" biasprm="0 0 -82"/>
    <!-- Lift: integrated-velocity servo, written out as a general actuator so it can carry the
         payload's weight: act integrates uz (dyntype integrator); gear 10 makes uz = 1 a line
         speed of 0.1 m/s; gainprm kp = 1000 and biasprm[1] = -kp give a joint stiffness
         kp*gear^2 = 1e5 N/m about the integrated target, biasprm[2] = -20 gives 2000 N s/m of
         damping (over-critical), and biasprm[0] = -0.981 holds the nominal 1 kg payload's
         9.81 N exactly (force on the joint = gear * bias), so the crane starts in equilibrium.
         A heavier payload sags by its extra weight / 1e5 N/m. -->
    <general name="uz" joint="lift" gear="10" ctrlrange="-1 1" dyntype="integrator"
             gaintype="fixed" gainprm="1000" biastype="affine" biasprm="-0.981 -1000 -20"
             actrange="-4 4"/>
  </actuator>

  <sensor>
    <jointpos name="x" joint="x"/>
    <jointpos name="y" joint="y"/>
    <tendonpos name="l" tendon="line_length"/>
    <jointpos name="alpha" joint="alpha"/>
    <jointpos name="beta" joint="beta"/>
    <jointvel name="xdot" joint="x"/>
    <jointvel name="ydot" joint="y"/>
    <jointvel name="alphadot" joint="alpha"/>
    <jointvel name="betadot" joint="beta"/>
  </sensor>
</mujoco>
