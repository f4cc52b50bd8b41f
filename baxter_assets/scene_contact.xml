<mujoco model="baxter contact scene">
  <!-- scene.xml (robot, floor, light) plus the time-varying compliant environment in front of the
       right hand, simulated by the admittance_bench.compliant_env engine plugin (see
       admittance_bench/plugin/README.md). At the `home` keyframe the right hand site sits at
       x = 0.80 m pointing along world +x; the surface is 3 cm ahead of it (x = 0.83 m), with its
       outward normal towards the robot (-x), so the interaction direction is world +x. The surface
       body is a mocap body: experiments may move it (mocap_pos) to place the surface elsewhere. -->
  <include file="scene.xml"/>

  <extension>
    <plugin plugin="admittance_bench.compliant_env">
      <instance name="compliant_env">
        <config key="site" value="right_hand"/>
        <config key="surface" value="compliant_surface"/>
        <!-- eq. (76) sampled at the outer-loop period T = 0.01 s, scaled to N:
             K = scale (1 + c(k)) [N/m], C = scale c(k) [N s/m] -->
        <config key="profile" value="paper"/>
        <config key="scale" value="1000"/>
        <config key="period" value="0.01"/>
        <config key="rate" value="1"/>
        <config key="clamp" value="true"/>
      </instance>
    </plugin>
  </extension>

  <worldbody>
    <body name="compliant_environment" mocap="true" pos="0.83 -0.3 1.15">
      <site name="compliant_surface" zaxis="-1 0 0" size="0.005" rgba="1 0.5 0 1"/>
      <!-- visual only: the contact force comes from the plugin, not from MuJoCo's collisions -->
      <geom name="compliant_surface_visual" type="box" pos="0.01 0 0" size="0.01 0.15 0.15"
            contype="0" conaffinity="0" mass="0" rgba="0.9 0.55 0.2 0.5"/>
    </body>
  </worldbody>

  <sensor>
    <!-- [f [N] along +x (negative pushes the hand back), delta [m], K [N/m], C [N s/m], d delta/dt [m/s]] -->
    <plugin name="compliant_env" instance="compliant_env"/>
  </sensor>
</mujoco>
