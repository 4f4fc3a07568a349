<!--
  Log-cabin foam beam (Schoen & Rus, Sec. V): a long flat section, a diamond-shaped support at
  each end and a raised gripping area in the centre. One free body; geometry and its reasons in
  README.md. Part frame: origin at the centre of the 0.320 x 0.070 x 0.040 m collision bounding
  box, x along the beam, fingers close across y.
-->
<mujoco model="beam">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="beam">
      <geom type="box"/>
      <site group="4" rgba="1 0.5 0 1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="foam_beige"/>
        <default class="visual_grip">
          <geom material="foam_beige_dark"/>
        </default>
      </default>
      <!-- EPS foam 30 kg/m^3; contype/conaffinity 3 = robots (bit 1) + floor (bit 2). -->
      <default class="collision">
        <geom group="3" density="30" contype="3" conaffinity="3" condim="3"
              friction="0.7 0.005 0.0001" rgba="0.9 0.6 0.2 0.4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="foam_beige" rgba="0.90 0.83 0.68 1" specular="0.05" shininess="0.05"/>
    <material name="foam_beige_dark" rgba="0.82 0.73 0.56 1" specular="0.05" shininess="0.05"/>
  </asset>

  <worldbody>
    <body name="part" childclass="beam">
      <freejoint name="part_free"/>
      <!-- end supports: 0.0495 m squares turned 45 deg about z, diagonals 0.070 along x and y -->
      <geom name="support_pos" class="collision" size="0.02475 0.02475 0.020" pos="0.125 0 0"
            quat="0.9238795325112867 0 0 0.3826834323650898"/>
      <geom name="support_neg" class="collision" size="0.02475 0.02475 0.020" pos="-0.125 0 0"
            quat="0.9238795325112867 0 0 0.3826834323650898"/>
      <!-- long flat section, z -0.016 ... -0.004: clear of the floor -->
      <geom name="flat" class="collision" size="0.125 0.010 0.006" pos="0 0 -0.010"/>
      <!-- raised gripping area, z -0.004 ... +0.020: top flush with the support tops -->
      <geom name="grip" class="collision" size="0.070 0.012 0.012" pos="0 0 0.008"/>

      <geom class="visual" size="0.02475 0.02475 0.020" pos="0.125 0 0"
            quat="0.9238795325112867 0 0 0.3826834323650898"/>
      <geom class="visual" size="0.02475 0.02475 0.020" pos="-0.125 0 0"
            quat="0.9238795325112867 0 0 0.3826834323650898"/>
      <geom class="visual" size="0.125 0.010 0.006" pos="0 0 -0.010"/>
      <geom class="visual_grip" size="0.070 0.012 0.012" pos="0 0 0.008"/>

      <site name="grasp_site" pos="0 0 0.008" size="0.004"/>
    </body>
  </worldbody>
</mujoco>
