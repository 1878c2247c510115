<!--
  KUKA LBR iiwa 14 R820, torque-controlled, built by screwsim from published facts
  (kinematics, link inertials, joint and torque limits: see ../shared/SPEC.md and
  docs/MODEL.md). No meshes: links are capsules for the eye only; they do not collide.

  Joint axes are each body's local z. The flange is link7's site "flange" (z out of the
  flange face). The tool (F/T sensor, screwdriver) is attached to link7 by
  screwsim.scene at run time.

  Drive-train parameters (our choice, documented in docs/MODEL.md):
    armature  = reflected rotor inertia (kg m^2), order of rotor inertia x gear ratio^2
    damping   = viscous gear friction (N m s / rad), integrated implicitly (implicitfast)
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="iiwa">
      <joint type="hinge" axis="0 0 1" damping="0.5" limited="true"/>
      <geom type="capsule" contype="0" conaffinity="0" group="1" density="0" rgba="0.92 0.45 0.02 1"/>
      <motor ctrllimited="true"/>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="iiwa">
      <geom name="base_vis" type="cylinder" size="0.07 0.0775" pos="0 0 0.0775" rgba="0.3 0.3 0.3 1"/>
      <body name="link1" pos="0 0 0.1575" quat="1 0 0 0">
        <inertial pos="0 -0.03 0.12" mass="5.76" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="j1" range="-2.96706 2.96706" armature="0.4"/>
        <geom name="link1_vis" fromto="0 0 0.02 0 0 0.2" size="0.065"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial pos="0.0003 0.059 0.042" mass="6.35" diaginertia="0.0305 0.0304 0.011"/>
          <joint name="j2" range="-2.0944 2.0944" armature="0.4"/>
          <geom name="link2_vis" fromto="0 0 0 0 0.18 0" size="0.065"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial pos="0 0.03 0.13" mass="3.5" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="j3" range="-2.96706 2.96706" armature="0.25"/>
            <geom name="link3_vis" fromto="0 0 0.0 0 0 0.2" size="0.06"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial pos="0 0.067 0.034" mass="3.5" diaginertia="0.017 0.0164 0.006"/>
              <joint name="j4" range="-2.0944 2.0944" armature="0.25"/>
              <geom name="link4_vis" fromto="0 0 0 0 0.17 0" size="0.06"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial pos="0.0001 0.021 0.076" mass="3.5" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="j5" range="-2.96706 2.96706" armature="0.1"/>
                <geom name="link5_vis" fromto="0 0 0.0 0 0 0.19" size="0.055"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial pos="0 0.0006 0.0004" mass="1.8" diaginertia="0.0049 0.0047 0.0036"/>
                  <joint name="j6" range="-2.0944 2.0944" armature="0.1"/>
                  <geom name="link6_vis" fromto="0 0 -0.02 0 0.06 0" size="0.055"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial pos="0 0 0.02" mass="1.2" diaginertia="0.001 0.001 0.001"/>
                    <joint name="j7" range="-3.05433 3.05433" armature="0.05"/>
                    <geom name="link7_vis" type="cylinder" size="0.045 0.0225" pos="0 0 0.0225" rgba="0.3 0.3 0.3 1"/>
                    <site name="flange" pos="0 0 0.045" size="0.005" group="4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m1" joint="j1" class="iiwa" ctrlrange="-320 320"/>
    <motor name="m2" joint="j2" class="iiwa" ctrlrange="-320 320"/>
    <motor name="m3" joint="j3" class="iiwa" ctrlrange="-176 176"/>
    <motor name="m4" joint="j4" class="iiwa" ctrlrange="-176 176"/>
    <motor name="m5" joint="j5" class="iiwa" ctrlrange="-110 110"/>
    <motor name="m6" joint="j6" class="iiwa" ctrlrange="-40 40"/>
    <motor name="m7" joint="j7" class="iiwa" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
