<mujoco model="baxter press scene">
  <!-- scene.xml (robot, floor, light) plus a planar compliant surface for the seven-joint
       interaction tasks (experiment=press3d, experiment=wipe), simulated by the
       admittance_bench.compliant_env engine plugin (see admittance_bench/plugin/README.md).
       The surface is a mocap body: the tasks place it at the configured pose (a table top pressed
       from above, or a tilted wall) before the interaction starts. As written it is a table top
       (the `compliant_surface` site, z-axis = outward normal, world +z) parked on the floor under
       the hand: the copies of the model that the model-based controllers and the true inverse
       dynamics evaluate keep this pose, and the plugin's force is part of every MjData of the
       model, so it must stay out of the arm's reach there. In the `table` keyframe the right
       hand (site at x = 0.75, y = -0.35, z = 0.95 m) points straight down; in `home` (the start
       of the wall task) along world +x. -->
  <include file="scene.xml"/>

  <extension>
    <plugin plugin="admittance_bench.compliant_env">
      <instance name="compliant_env">
        <config key="site" value="right_hand"/>
        <config key="surface" value="compliant_surface"/>
        <config key="profile" value="paper"/>
        <config key="scale" value="1000"/>
        <config key="period" value="0.01"/>
        <config key="rate" value="1"/>
        <config key="clamp" value="true"/>
      </instance>
    </plugin>
  </extension>

  <worldbody>
    <body name="compliant_environment" mocap="true" pos="0.75 -0.35 0">
      <site name="compliant_surface" zaxis="0 0 1" size="0.005" rgba="1 0.5 0 1"/>
      <!-- visual only: the contact force comes from the plugin, not from MuJoCo's collisions -->
      <geom name="compliant_surface_visual" type="box" pos="0 0 -0.01" size="0.25 0.25 0.01"
            contype="0" conaffinity="0" mass="0" rgba="0.9 0.55 0.2 0.5"/>
    </body>
  </worldbody>

  <sensor>
    <!-- [f [N] along the interaction direction -n (negative pushes the hand back), delta [m],
         K [N/m], C [N s/m], d delta/dt [m/s]] -->
    <plugin name="compliant_env" instance="compliant_env"/>
  </sensor>

  <keyframe>
    <!-- the right arm found by CLIK (position and orientation) from `home`: the hand points down
         (its z-axis along world -z) at (0.75, -0.35, 0.95) m; the left arm as in `home` -->
    <key name="table"
         qpos="0.620466 -0.487752 0.055375 1.231746 -0.066320 0.828558 -0.094122 0 -0.55 0 0.75 0 1.26 0"
         ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
