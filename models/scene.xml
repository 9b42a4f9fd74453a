<!-- The KR 210 R2700 extra on its track, with a floor, lights and cameras.
     Open it in MuJoCo's viewer (simulate scene.xml) or load it with mj_loadXML. -->
<mujoco model="kr210_r2700_extra scene">
  <include file="kr210_r2700_extra.xml"/>

  <statistic center="2 1.2 1.2" extent="3.5"/>

  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="-130" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.45 0.6 0.75" rgb2="0.05 0.05 0.08" width="512"
             height="3072"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.3" rgb2="0.35 0.37 0.4"
             width="300" height="300" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="floor" texture="grid" texrepeat="10 10" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="2 -2 6" dir="0 0.3 -1" directional="true"/>
    <light name="spot" pos="2 4 5" dir="0 -0.5 -1" diffuse="0.4 0.4 0.4"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="0" conaffinity="0"/>
    <!-- Looking at the robot from the side of the track, slightly from above. -->
    <camera name="overview" pos="6.5 -4.5 3.4" xyaxes="0.785 0.62 0 -0.187 0.237 0.953"/>
    <!-- Facing the robot (at E1 = -2000 mm) from in front of the track. -->
    <camera name="front" pos="2 7.5 1.8" xyaxes="-1 0 0 0 -0.092 0.996"/>
  </worldbody>
</mujoco>
