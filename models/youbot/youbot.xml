<!--
  KUKA youBot (holonomic base, 5-DoF arm, two-finger gripper), authored from primitives. The
  letters in the comments (A, A-rc, D, W, L, MR, MAN) are the sources listed in README.md in this
  folder, which also gives the simplifications.

  Zero convention: the straight-up "candle" pose is q = 0 for every arm joint, with the URDF's
  joint axes, so q_here = q_urdf - offset, offsets (169, 65, -146, 102.5, 167.5) deg.
  Units: m, kg, s, rad. The robot only: no floor, light or keyframe (see scene.xml).

  Contact bits: the base box is contype/conaffinity 1 (robots), arm and gripper 3 (robots +
  floor); parts use 3 and the floor 2, so the base never pays for the floor.
-->
<mujoco model="youbot">
  <compiler angle="radian" autolimits="true"/>

  <!-- The velocity and position actuators' kv terms need an implicit integrator. -->
  <option integrator="implicitfast"/>

  <default>
    <default class="youbot">
      <joint damping="0" armature="0"/>
      <geom type="box"/>
      <site group="4" size="0.006" rgba="1 0.2 0.2 1"/>

      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="youbot_orange"/>
        <default class="visual_dark">
          <geom material="youbot_black"/>
        </default>
        <default class="visual_wheel">
          <geom type="cylinder" material="youbot_black"/>
        </default>
      </default>

      <default class="collision">
        <geom group="3" density="0" contype="3" conaffinity="3" condim="3"
              friction="0.8 0.005 0.0001" rgba="0.5 0.5 0.9 0.4"/>
        <default class="collision_base">
          <geom contype="1" conaffinity="1"/>
        </default>
        <!-- Stand-ins for the paper's sandpaper discs: high friction, higher priority than the
             parts' faces (so these parameters win), condim 4 for torsional friction. -->
        <default class="finger_pad">
          <geom priority="1" condim="4" friction="1.5 0.005 0.0001" solref="0.004 1"
                solimp="0.95 0.99 0.001 0.5 2" rgba="0.2 0.8 0.2 0.6"/>
        </default>
      </default>

      <!-- Base: planar joints standing in for the mecanum wheels, world-frame velocity
           actuators. forcerange = total robot mass 28.066 kg x 1.25 m/s^2; yaw torque =
           yaw inertia at home (1.17 kg m^2) x 1.6 rad/s^2. -->
      <default class="base_slide">
        <joint type="slide" damping="0" limited="false"/>
        <velocity kv="1500" ctrlrange="-0.8 0.8" forcerange="-35.08 35.08"/>
      </default>
      <default class="base_yaw">
        <joint type="hinge" damping="0" limited="false"/>
        <velocity kv="60" ctrlrange="-1.6 1.6" forcerange="-1.866 1.866"/>
      </default>

      <!-- Arm: candle-zero ranges (A, W, A-rc), effort limits (A) as joint actuatorfrcrange
           (which also caps the controller's gravity compensation) and actuator forcerange. -->
      <default class="arm">
        <joint type="hinge" axis="0 1 0" actuatorgravcomp="true"/>
        <default class="arm_joint_1">
          <joint axis="0 0 -1" range="-2.94961 2.94961" armature="0.10" damping="0.5"
                 actuatorfrcrange="-9.5 9.5"/>
          <position ctrlrange="-2.94961 2.94961" kp="300" kv="20" forcerange="-9.5 9.5"/>
        </default>
        <default class="arm_joint_2">
          <joint range="-1.13446 1.57080" armature="0.10" damping="0.5"
                 actuatorfrcrange="-9.5 9.5"/>
          <position ctrlrange="-1.13446 1.57080" kp="300" kv="20" forcerange="-9.5 9.5"/>
        </default>
        <default class="arm_joint_3">
          <joint range="-2.63545 2.54818" armature="0.05" damping="0.3"
                 actuatorfrcrange="-6 6"/>
          <position ctrlrange="-2.63545 2.54818" kp="200" kv="9" forcerange="-6 6"/>
        </default>
        <default class="arm_joint_4">
          <joint range="-1.78896 1.78896" armature="0.02" damping="0.1"
                 actuatorfrcrange="-2 2"/>
          <position ctrlrange="-1.78896 1.78896" kp="60" kv="3" forcerange="-2 2"/>
        </default>
        <default class="arm_joint_5">
          <joint axis="0 0 -1" range="-2.92343 2.92343" armature="0.01" damping="0.05"
                 actuatorfrcrange="-1 1"/>
          <position ctrlrange="-2.92343 2.92343" kp="20" kv="1" forcerange="-1 1"/>
        </default>
      </default>

      <!-- Fingers: 0 (at the mount gap) ... 0.0115 m open each (A, D). damping = grip force /
           0.05 m/s: the fingers close at 5 cm/s against the force limit (robot.py). -->
      <default class="finger">
        <joint type="slide" range="0 0.0115" armature="0.05" damping="200"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="youbot_orange" rgba="0.95 0.45 0.05 1" specular="0.3" shininess="0.3"/>
    <material name="youbot_black" rgba="0.12 0.12 0.12 1" specular="0.2" shininess="0.2"/>
    <material name="youbot_grey" rgba="0.55 0.55 0.58 1" specular="0.3" shininess="0.3"/>
  </asset>

  <worldbody>
    <!-- Root at floor level under the base centre. -->
    <body name="base_footprint" childclass="youbot">
      <joint name="base_x" class="base_slide" axis="1 0 0"/>
      <joint name="base_y" class="base_slide" axis="0 1 0"/>
      <joint name="base_yaw" class="base_yaw" axis="0 0 1"/>

      <body name="base_link" pos="0 0 0.0815">
        <!-- 22 kg (A); inertia of a uniform 0.570 x 0.360 x 0.100 box. -->
        <inertial pos="0 0 0" mass="22.0" diaginertia="0.25593 0.61402 0.83317"/>
        <geom name="base_collision" class="collision_base" size="0.285 0.180 0.050"/>
        <geom class="visual_dark" size="0.285 0.180 0.050"/>
        <geom class="visual" size="0.200 0.181 0.040" pos="0 0 0.0"/>
        <!-- mecanum wheels, visual only: r 0.0475 (A, D, MR), centres (+-0.228, +-0.158, -0.034) -->
        <geom class="visual_wheel" size="0.0475 0.025" pos="0.228 0.158 -0.034" zaxis="0 1 0"/>
        <geom class="visual_wheel" size="0.0475 0.025" pos="0.228 -0.158 -0.034" zaxis="0 1 0"/>
        <geom class="visual_wheel" size="0.0475 0.025" pos="-0.228 0.158 -0.034" zaxis="0 1 0"/>
        <geom class="visual_wheel" size="0.0475 0.025" pos="-0.228 -0.158 -0.034" zaxis="0 1 0"/>
        <site name="base_marker" pos="0 0 0.050"/>

        <!-- Arm mount (A). -->
        <body name="arm_link_0" pos="0.143 0 0.046">
          <inertial pos="0 0 0.039" mass="0.961" diaginertia="0.002565 0.002565 0.004156"/>
          <geom name="arm_link_0_collision" class="collision" type="cylinder" size="0.093 0.039"
                pos="0 0 0.039"/>
          <geom class="visual_dark" type="cylinder" size="0.093 0.039" pos="0 0 0.039"/>

          <!-- J1 axis at x = 0.024 on the mount, 0.167 on the base (A). -->
          <body name="arm_link_1" pos="0.024 0 0.096" gravcomp="1">
            <joint name="arm_joint_1" class="arm_joint_1"/>
            <inertial pos="0 0 0.033" mass="1.390" diaginertia="0.00295 0.00601 0.00588"/>
            <geom name="arm_link_1_collision" class="collision" type="cylinder"
                  size="0.080 0.051" pos="0 0 0.033"/>
            <geom class="visual" type="cylinder" size="0.080 0.051" pos="0 0 0.033"/>

            <!-- J2: a1 = 0.033 ahead of J1 (A), 0.147 above the mount (d1: MAN, MR). -->
            <body name="arm_link_2" pos="0.033 0 0.051" gravcomp="1">
              <joint name="arm_joint_2" class="arm_joint_2"/>
              <inertial pos="0 0 0.0775" mass="1.318" diaginertia="0.00311 0.00316 0.00058"/>
              <geom name="arm_link_2_collision" class="collision" size="0.037 0.041 0.111"
                    pos="0 0 0.0775"/>
              <geom class="visual" size="0.037 0.041 0.111" pos="0 0 0.0775"/>
              <geom class="visual_dark" type="cylinder" size="0.030 0.042" zaxis="0 1 0"/>

              <!-- J3: a2 = 0.155 (A). -->
              <body name="arm_link_3" pos="0 0 0.155" gravcomp="1">
                <joint name="arm_joint_3" class="arm_joint_3"/>
                <inertial pos="0 0 0.0675" mass="0.821" diaginertia="0.00173 0.00185 0.00042"/>
                <geom name="arm_link_3_collision" class="collision" size="0.032 0.027 0.096"
                      pos="0 0 0.0675"/>
                <geom class="visual" size="0.032 0.027 0.096" pos="0 0 0.0675"/>
                <geom class="visual_dark" type="cylinder" size="0.028 0.028" zaxis="0 1 0"/>

                <!-- J4: a3 = 0.135 (A). -->
                <body name="arm_link_4" pos="0 0 0.135" gravcomp="1">
                  <joint name="arm_joint_4" class="arm_joint_4"/>
                  <inertial pos="0 0 0.059" mass="0.769" diaginertia="0.00068 0.00106 0.00066"/>
                  <geom name="arm_link_4_collision" class="collision" size="0.029 0.050 0.059"
                        pos="0 0 0.059"/>
                  <geom class="visual" size="0.029 0.050 0.059" pos="0 0 0.059"/>
                  <geom class="visual_dark" type="cylinder" size="0.026 0.051" zaxis="0 1 0"/>

                  <!-- J5: 0.130 above J4 (A; the URDF's -0.002 x offset is dropped). -->
                  <body name="arm_link_5" pos="0 0 0.130" gravcomp="1">
                    <joint name="arm_joint_5" class="arm_joint_5"/>
                    <inertial pos="0 0 0" mass="0.687" diaginertia="0.000193 0.000160 0.000069"/>
                    <geom name="arm_link_5_collision" class="collision" size="0.027 0.048 0.015"/>
                    <geom class="visual_dark" size="0.027 0.048 0.015"/>

                    <!-- Gripper palm at the link-5 origin (A); its pads' centre (the tool
                         point) 0.0875 out, so J4 -> tool = 0.2175 (d5: MAN). The palm face is
                         0.0285 m behind the tool point, so a 40 mm cube fits centred. -->
                    <body name="gripper_palm_link" gravcomp="1">
                      <inertial pos="0 0 0.032" mass="0.1" diaginertia="9.79e-5 4.51e-5 9.45e-5"/>
                      <geom name="gripper_palm_collision" class="collision"
                            size="0.025 0.047 0.027" pos="0 0 0.032"/>
                      <geom class="visual_dark" size="0.025 0.047 0.027" pos="0 0 0.032"/>
                      <site name="arm_marker" pos="0 0 0.042"/>
                      <site name="pinch_site" pos="0 0 0.0875" size="0.004" rgba="0.2 1 0.2 1"/>

                      <!-- Finger frames sit on the pad faces: y = +-mount_gap/2 (set from
                           Python by youbotsim.physics.robot.set_finger_mount_gap; default for the
                           beam, grip_width 0.024 -> gap 0.010). -->
                      <body name="gripper_finger_link_l" pos="0 0.005 0" gravcomp="1">
                        <joint name="gripper_finger_joint_l" class="finger" axis="0 1 0"/>
                        <inertial pos="0 0.007 0.077" mass="0.01" diaginertia="1.85e-6 1.99e-6 4.6e-7"/>
                        <geom name="finger_pad_l" class="finger_pad" size="0.0095 0.001 0.012"
                              pos="0 0.001 0.0875"/>
                        <geom name="finger_l_collision" class="collision"
                              size="0.0095 0.007 0.0225" pos="0 0.009 0.077"/>
                        <geom class="visual_dark" size="0.0095 0.007 0.0225" pos="0 0.009 0.077"/>
                        <geom class="visual" size="0.0095 0.001 0.012" pos="0 0.001 0.0875"
                              material="youbot_grey"/>
                      </body>
                      <body name="gripper_finger_link_r" pos="0 -0.005 0" gravcomp="1">
                        <joint name="gripper_finger_joint_r" class="finger" axis="0 -1 0"/>
                        <inertial pos="0 -0.007 0.077" mass="0.01" diaginertia="1.85e-6 1.99e-6 4.6e-7"/>
                        <geom name="finger_pad_r" class="finger_pad" size="0.0095 0.001 0.012"
                              pos="0 -0.001 0.0875"/>
                        <geom name="finger_r_collision" class="collision"
                              size="0.0095 0.007 0.0225" pos="0 -0.009 0.077"/>
                        <geom class="visual_dark" size="0.0095 0.007 0.0225" pos="0 -0.009 0.077"/>
                        <geom class="visual" size="0.0095 0.001 0.012" pos="0 -0.001 0.0875"
                              material="youbot_grey"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- adjacent links and the arm base, which sits on the base plate by design -->
    <exclude body1="base_link" body2="arm_link_0"/>
    <exclude body1="base_link" body2="arm_link_1"/>
    <exclude body1="arm_link_0" body2="arm_link_1"/>
    <exclude body1="arm_link_1" body2="arm_link_2"/>
    <exclude body1="arm_link_2" body2="arm_link_3"/>
    <exclude body1="arm_link_3" body2="arm_link_4"/>
    <exclude body1="arm_link_4" body2="arm_link_5"/>
    <exclude body1="arm_link_5" body2="gripper_palm_link"/>
    <exclude body1="arm_link_4" body2="gripper_palm_link"/>
    <exclude body1="gripper_palm_link" body2="gripper_finger_link_l"/>
    <exclude body1="gripper_palm_link" body2="gripper_finger_link_r"/>
  </contact>

  <equality>
    <!-- the fingers move together (one motor, A/D) -->
    <joint name="gripper_fingers" joint1="gripper_finger_joint_l" joint2="gripper_finger_joint_r"
           polycoef="0 1 0 0 0" solref="0.004 1"/>
  </equality>

  <tendon>
    <!-- length = total opening beyond the mount gap [m], 0 ... 0.023 -->
    <fixed name="gripper_split">
      <joint joint="gripper_finger_joint_l" coef="1"/>
      <joint joint="gripper_finger_joint_r" coef="1"/>
    </fixed>
  </tendon>

  <actuator>
    <velocity name="base_x" class="base_slide" joint="base_x"/>
    <velocity name="base_y" class="base_slide" joint="base_y"/>
    <velocity name="base_yaw" class="base_yaw" joint="base_yaw"/>
    <position name="arm_joint_1" class="arm_joint_1" joint="arm_joint_1"/>
    <position name="arm_joint_2" class="arm_joint_2" joint="arm_joint_2"/>
    <position name="arm_joint_3" class="arm_joint_3" joint="arm_joint_3"/>
    <position name="arm_joint_4" class="arm_joint_4" joint="arm_joint_4"/>
    <position name="arm_joint_5" class="arm_joint_5" joint="arm_joint_5"/>
    <!-- ctrl: total opening [m]; each pad presses on the part with at most grip_force = 10 N
         (the forcerange; set by youbotsim.physics.robot.set_grip_force). -->
    <position name="gripper" tendon="gripper_split" kp="2000" kv="0" ctrlrange="0 0.023"
              forcerange="-10 10"/>
  </actuator>
</mujoco>
