<!--
  Blue styrofoam cube (Schoen & Rus, Sec. IX): a 0.040 m cube with high-friction faces (the paper
  glued sandpaper discs on them; here the collision box has a high friction coefficient and the
  discs are drawn as thin visual patches). One free body; see README.md.
-->
<mujoco model="cube_blue">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="cube">
      <geom type="box"/>
      <site group="4" rgba="1 0.5 0 1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="foam_blue"/>
        <default class="sandpaper">
          <geom material="sandpaper" size="0.012 0.012 0.0004"/>
        </default>
      </default>
      <!-- styrofoam 30 kg/m^3; contype/conaffinity 3 = robots (bit 1) + floor (bit 2). -->
      <default class="collision">
        <geom group="3" density="30" contype="3" conaffinity="3" condim="3"
              friction="1.2 0.005 0.0001" rgba="0.9 0.6 0.2 0.4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="foam_blue" rgba="0.12 0.32 0.85 1" specular="0.1" shininess="0.1"/>
    <material name="sandpaper" rgba="0.35 0.32 0.27 1" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <body name="part" childclass="cube">
      <freejoint name="part_free"/>
      <geom name="box" class="collision" size="0.020 0.020 0.020"/>
      <geom class="visual" size="0.020 0.020 0.020"/>
      <!-- sandpaper patches on the four side faces (visual only) -->
      <geom class="sandpaper" pos="0 0.0202 0" quat="0.7071067811865476 0.7071067811865476 0 0"/>
      <geom class="sandpaper" pos="0 -0.0202 0" quat="0.7071067811865476 0.7071067811865476 0 0"/>
      <geom class="sandpaper" pos="0.0202 0 0" quat="0.7071067811865476 0 0.7071067811865476 0"/>
      <geom class="sandpaper" pos="-0.0202 0 0" quat="0.7071067811865476 0 0.7071067811865476 0"/>
      <site name="grasp_site" pos="0 0 0" size="0.004"/>
    </body>
  </worldbody>
</mujoco>
