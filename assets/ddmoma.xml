<mujoco model="ddmoma">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <body name="base">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1"/>
      <geom name="base_cylinder" type="cylinder" size="0.4 0.0775" pos="0 0 0.0775" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
      <geom name="chassis_keepout" type="cylinder" size="0.4 1.0305" pos="0 0 -0.8594999999999999" contype="0" conaffinity="0" group="4" rgba="0.2 0.6 0.9 0.15"/>
      <geom name="chassis" type="box" size="0.3425 0.285 0.0775" pos="0 0 0.0775" rgba="0.25 0.25 0.3 1" contype="0" conaffinity="0" group="1"/>
      <body name="link0" pos="0 0.115 0.17099999999999999" quat="0.9238795325112867 0 0 -0.3826834323650898">
        <geom name="link0_visual" type="capsule" fromto="0 0 0 0 0 0.139" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
        <geom name="arm_sphere_0" type="sphere" size="0.06" pos="0 0 0.049" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
        <geom name="arm_sphere_1" type="sphere" size="0.06" pos="0 0 0.139" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
        <body name="link1" pos="0 0 0.139">
          <joint name="joint1" type="hinge" axis="0 0 1" range="-3.1 3.1" limited="true"/>
          <geom name="link1_visual" type="capsule" fromto="0 0 0 0 0 0.1015" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
          <geom name="arm_sphere_2" type="sphere" size="0.08" pos="0 0 0.1015" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
          <body name="link2" pos="0 0 0.1015">
            <joint name="joint2" type="hinge" axis="0 1 0" range="-2.26 2.26" limited="true"/>
            <geom name="link2_visual" type="capsule" fromto="0 0 0 0 0 0.1525" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
            <geom name="arm_sphere_3" type="sphere" size="0.055" pos="0 0 0.0725" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
            <geom name="arm_sphere_4" type="sphere" size="0.055" pos="0 0 0.1525" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
            <body name="link3" pos="0 0 0.1525">
              <joint name="joint3" type="hinge" axis="0 0 1" range="-3.1 3.1" limited="true"/>
              <geom name="link3_visual" type="capsule" fromto="0 0 0 0 0 0.1035" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
              <geom name="arm_sphere_5" type="sphere" size="0.07" pos="0 0 0.1035" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
              <body name="link4" pos="0 0 0.1035">
                <joint name="joint4" type="hinge" axis="0 1 0" range="-2.355 2.355" limited="true"/>
                <geom name="link4_visual" type="capsule" fromto="0 0 0 0 0 0.1285" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
                <geom name="arm_sphere_6" type="sphere" size="0.055" pos="0 0 0.0585" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
                <geom name="arm_sphere_7" type="sphere" size="0.055" pos="0 0 0.1285" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
                <body name="link5" pos="0 0 0.1285">
                  <joint name="joint5" type="hinge" axis="0 0 1" range="-3.1 3.1" limited="true"/>
                  <geom name="link5_visual" type="capsule" fromto="0 0 0 0 0 0.0815" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
                  <geom name="arm_sphere_8" type="sphere" size="0.06" pos="0 0 0.0815" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
                  <body name="link6" pos="0 0 0.0815">
                    <joint name="joint6" type="hinge" axis="0 1 0" range="-2.23 2.23" limited="true"/>
                    <geom name="link6_visual" type="capsule" fromto="0 0 0 0 0 0.144" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
                    <geom name="arm_sphere_9" type="sphere" size="0.055" pos="0 0 0.074" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
                    <geom name="arm_sphere_10" type="sphere" size="0.055" pos="0 0 0.144" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
                    <body name="link7" pos="0 0 0.144">
                      <joint name="joint7" type="hinge" axis="0 0 1" range="-6.28 6.28" limited="true"/>
                      <geom name="link7_visual" type="capsule" fromto="0 0 0 0 0 0.05" size="0.035" rgba="0.8 0.8 0.85 1" contype="0" conaffinity="0" group="1"/>
                      <geom name="arm_sphere_11" type="sphere" size="0.08" pos="0 0 0.1" contype="1" conaffinity="2" group="3" rgba="0.9 0.3 0.2 0.3"/>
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
    <pair geom1="arm_sphere_0" geom2="arm_sphere_2"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_3"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_4"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_5"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_6"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_0" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_3"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_4"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_5"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_6"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_1" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_4"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_5"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_6"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_2" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_5"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_6"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_3" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_6"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_4" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_5" geom2="arm_sphere_7"/>
    <pair geom1="arm_sphere_5" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_5" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_5" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_5" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_6" geom2="arm_sphere_8"/>
    <pair geom1="arm_sphere_6" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_6" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_6" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_7" geom2="arm_sphere_9"/>
    <pair geom1="arm_sphere_7" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_7" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_8" geom2="arm_sphere_10"/>
    <pair geom1="arm_sphere_8" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_9" geom2="arm_sphere_11"/>
    <pair geom1="arm_sphere_3" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_4" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_5" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_6" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_7" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_8" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_9" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_10" geom2="chassis_keepout"/>
    <pair geom1="arm_sphere_11" geom2="chassis_keepout"/>
  </contact>
</mujoco>
