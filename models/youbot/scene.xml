<!--
  One youBot on a floor: `python -m mujoco.viewer --mjcf models/youbot/scene.xml`.
  The solver options are the team scene's (youbotsim.physics.options.PhysicsOptions defaults,
  chosen in ../parts/README.md): 4 ms, elliptic cones, impratio 30, Newton with 100 iterations and
  50 line-search iterations, island sleeping.
-->
<mujoco model="youbot scene">
  <include file="youbot.xml"/>

  <option timestep="0.004" cone="elliptic" impratio="30" integrator="implicitfast"
          iterations="100" ls_iterations="50" noslip_iterations="0" sleep_tolerance="0.001">
    <flag sleep="enable"/>
  </option>

  <statistic center="0.2 0 0.3" extent="1.0"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- contype/conaffinity 2: parts and the arm touch the floor, the base box does not -->
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="2"
          conaffinity="2"/>
  </worldbody>

  <keyframe>
    <!-- qpos: base_x base_y base_yaw, arm_joint_1..5, fingers l r (open);
         ctrl: base velocities, arm targets, gripper opening -->
    <key name="home"
         qpos="0 0 0  0 -0.2 1.3 1.6 0  0.0115 0.0115"
         ctrl="0 0 0  0 -0.2 1.3 1.6 0  0.023"/>
  </keyframe>
</mujoco>
