<!--
  diffdrive.xml: the unicycle (differential-drive) robot of Section 4 of the paper, for MuJoCo.

  Paper values: m0 = 0.5 kg (total), I0 = 0.5 kg m^2 (yaw, about the axle midpoint Q),
  R = 0.1 m (wheel radius), L = 1 m (half axle), two driven wheels and a caster.

  Frames and conventions
    - The chassis body frame origin is the axle midpoint Q, at wheel-axle height (z = R = 0.1 m
      above the floor when resting); body +x is the heading, +y points to the LEFT wheel, +z up.
    - State read-out: q = [x, y, yaw] from the free joint (qpos[0:2]; yaw from the quaternion
      qpos[3:7], yaw = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)); unwrap it between samples);
      v = [forward speed, yaw rate] = [world linear velocity (qvel[0:3]) projected on the
      heading (cos yaw, sin yaw, 0), world yaw rate]. Note: MuJoCo's free-joint qvel[3:6] is the
      angular velocity in the BODY frame; for a level chassis its z component is the yaw rate
      (or use data.cvel / mj_objectVelocity in the world frame).
    - Actuators, in this order (the paper's tau = [tau1, tau2] with B1 = 1/R [[1, 1], [L, -L]],
      so tau1 - tau2 > 0 turns the robot left):
        ctrl[0] = tau1 = RIGHT wheel (y = -1 m)
        ctrl[1] = tau2 = LEFT  wheel (y = +1 m)
      Both hinges have their axis along body +y, so a positive torque drives the robot forward
      (rotation about +y moves the contact point, at -z, towards -x: the wheel rolls to +x).
      Motors: gear 1, ctrl in N m at the wheel, no ctrlrange (the controller clips; the
      traction limit, not the motor, is what matters here).

  Tyre friction (what an example changes)
    - The wheel geoms have priority="1", so a wheel-floor contact uses the WHEEL geom's
      friction and condim (MuJoCo uses the higher-priority geom's contact parameters; with equal
      priority it would take the element-wise max of the two geoms' friction). Change the tyre
      friction mu with model.geom_friction[wheel_geom_id, 0] = mu (both wheels), or edit
      friction="0.8 ..." below. The floor's own friction (1.0) is then irrelevant for the wheels.
    - condim 3 (sliding friction only, no torsional / rolling friction): the paper's point
      contact. Elliptic friction cone (cone="elliptic") so the friction limit is the circle
      sqrt(f_long^2 + f_lat^2) <= mu N that the traction estimate uses; impratio = 10 makes
      the friction constraint stiffer than the normal one (less creep under a static friction
      load; it does NOT remove the steady-turn creep below, which solref sets).
    - solref="0.004 1" on the wheels (default 0.02): MuJoCo's friction constraint is a
      velocity-level soft constraint with reference acceleration -b v_slip, b = 2 / (dmax
      timeconst); in a steady turn the contact point's centripetal acceleration a_c ~ v w is
      then balanced by a steady sideways creep v_slip ~ a_c dmax timeconst / 2, independent of
      mu, impratio and noslip_iterations (all measured). On the paper's circle (v = 2, w = 1)
      the default 0.02 gives 0.019 m/s of sideways drift of the axle midpoint and a 0.04 m
      steady tracking offset; 0.004 (4 timesteps, the stability floor is 2) cuts it 5x. A real
      tyre's slip angle behaves alike (lateral slip proportional to lateral force).

  Wheel collision shape
    - Each wheel collides as a SPHERE of radius R (invisible) centred on the hub; a thin
      cylinder of the same radius is drawn (visual only). The sphere touches the floor at one
      point directly below the hub, the paper's rolling point contact, with rolling radius
      exactly R. A collision cylinder was tried first and rejected: MuJoCo's plane-cylinder
      collider puts two contacts on the tyre's edges, displaced from the point below the hub
      while turning, whose friction constraints fight each other (opposing tangential forces of
      2-3 N on a 1.2 N normal load); a robot spinning in place with tau = [0.1, -0.1] N m then
      slipped by 0.56 m/s at mu = 0.8 and 1.26 m/s at mu = 2 after 1 s, against 0.0075 m/s of
      soft-contact creep with the sphere.

  Casters
    - Two frictionless spheres (front and back, x = +-0.6 m) so the robot cannot pitch over.
      condim="1" with priority="2": a caster-floor contact is frictionless (normal force only),
      so the casters give no traction and no lateral resistance (an ideal swivel caster).
    - The chassis COM is at the axle midpoint (at axle height), so in equilibrium the casters
      carry no load. They sit 2 mm ABOVE the floor at rest (sphere bottom at z = -0.098 in the
      body frame, the wheel bottom at -0.1): with soft contacts, casters touching the floor would
      share the normal load and take traction away from the wheels. They touch only if the
      chassis pitches by more than about 0.2 deg (2 mm over 0.6 m), e.g. under hard braking.

  Mass and inertia
    - Total 0.5 kg: chassis 0.48 kg + two wheels of 0.01 kg each (casters and visual geoms are
      massless: the chassis inertia is given explicitly with <inertial>, which overrides geoms).
    - Yaw inertia about Q: chassis izz = 0.47995 + wheels 2 (0.01 * 1^2 + 2.5e-5) = 0.5 kg m^2.
      Chassis ixx = iyy = 0.24 (a thin-disc-like distribution, ixx + iyy = izz).
    - Wheels: solid discs of radius 0.1, half-width 0.01 (the inertia is explicit, so the
      collision sphere does not change it): spin inertia 0.5 m r^2 = 5e-5 kg m^2,
      diameter inertia 0.25 m r^2 + m w^2 / 12 ~ 2.5e-5. Their spin inertia adds
      2 I_spin / R^2 = 0.01 kg to the effective mass and 2 I_spin L^2 / R^2 = 0.01 kg m^2 to the
      effective yaw inertia (2 % model error, absorbed by the controller).

  Time step
    - timestep 1e-3 s (1 kHz, equal to the fastest control rate) with the implicitfast
      integrator; the wheel contacts' time constant 0.004 s is 4 timesteps (MuJoCo needs >= 2).
      5e-4 gives the same tracking to 1e-3 m (checked); a control period must be a multiple of
      the timestep (1 ms, 2 ms, 5 ms for 1 kHz, 500 Hz, 200 Hz).
-->
<mujoco model="nhtrack_diffdrive">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="10 10" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light pos="0 0 8" dir="0 0 -1" directional="true"/>
    <!-- the floor: friction 1.0 (not used by the wheels, see the header) -->
    <geom name="floor" type="plane" size="20 20 0.1" material="grid" friction="1.0 0.005 0.0001"/>

    <!-- the reference circle of Section 4, radius 2 m about the origin (visual only) -->
    <site name="circle_marker" type="cylinder" pos="0 0 0.001" size="2 0.0005" rgba="1 1 1 0.15"/>

    <body name="chassis" pos="0 0 0.1">
      <freejoint name="root"/>
      <!-- COM at the axle midpoint Q; chassis share of the paper's m0 and I0 -->
      <inertial pos="0 0 0" mass="0.48" diaginertia="0.24 0.24 0.47995"/>
      <!-- visual only (massless, no collisions) -->
      <geom name="deck" type="box" size="0.4 0.9 0.01" pos="0 0 0.03" contype="0" conaffinity="0" rgba="0.2 0.5 0.8 1"/>
      <geom name="axle" type="capsule" fromto="0 -0.97 0 0 0.97 0" size="0.01" contype="0" conaffinity="0" rgba="0.5 0.5 0.5 1"/>
      <site name="heading" type="box" pos="0.35 0 0.045" size="0.05 0.02 0.005" rgba="1 0.3 0.2 1"/>

      <!-- casters: frictionless, 2 mm clear of the floor at rest (see the header) -->
      <geom name="caster_front" type="sphere" size="0.05" pos="0.6 0 -0.048" priority="2" condim="1" rgba="0.8 0.8 0.8 1"/>
      <geom name="caster_back" type="sphere" size="0.05" pos="-0.6 0 -0.048" priority="2" condim="1" rgba="0.8 0.8 0.8 1"/>

      <!-- RIGHT wheel (y = -1): the paper's tau1 -->
      <body name="wheel_right" pos="0 -1 0">
        <joint name="wheel_right" type="hinge" axis="0 1 0" damping="0" armature="0"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="2.5e-5 5e-5 2.5e-5"/>
        <geom name="wheel_right" type="sphere" size="0.1" priority="1" condim="3" solref="0.004 1" friction="0.8 0.005 0.0001" rgba="0.1 0.1 0.1 0"/>
        <geom name="wheel_right_visual" type="cylinder" size="0.1 0.01" quat="0.70710678 0.70710678 0 0" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>
      </body>
      <!-- LEFT wheel (y = +1): the paper's tau2 -->
      <body name="wheel_left" pos="0 1 0">
        <joint name="wheel_left" type="hinge" axis="0 1 0" damping="0" armature="0"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="2.5e-5 5e-5 2.5e-5"/>
        <geom name="wheel_left" type="sphere" size="0.1" priority="1" condim="3" solref="0.004 1" friction="0.8 0.005 0.0001" rgba="0.1 0.1 0.1 0"/>
        <geom name="wheel_left_visual" type="cylinder" size="0.1 0.01" quat="0.70710678 0.70710678 0 0" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- order matters: ctrl[0] = tau1 (right), ctrl[1] = tau2 (left); torque in N m -->
    <motor name="tau1_right" joint="wheel_right" gear="1"/>
    <motor name="tau2_left" joint="wheel_left" gear="1"/>
  </actuator>

  <sensor>
    <framepos name="chassis_pos" objtype="body" objname="chassis"/>
    <framequat name="chassis_quat" objtype="body" objname="chassis"/>
    <framelinvel name="chassis_linvel" objtype="body" objname="chassis"/>
    <frameangvel name="chassis_angvel" objtype="body" objname="chassis"/>
  </sensor>
</mujoco>
