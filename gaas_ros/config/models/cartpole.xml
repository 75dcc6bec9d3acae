<!-- Cart-pole for gaas_ros (docs/mujoco.md): a 1 kg cart on a rail (slide joint "slider", x along the rail)
     and a 0.1 kg pole of length 0.6 m on a hinge ("hinge", about y), upright at qpos0 (angle 0).
     One motor on the slider: u is the force on the cart [N] (gear 1, no control limit: the certificate's
     ‖u‖ ≤ b bounds it). RK4 at 2 ms: the integrator's own error is far below the linearization's. -->
<mujoco model="cartpole">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0"/>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <geom name="rail" type="capsule" fromto="-5 0 0 5 0 0" size="0.01"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0"/>
      <geom name="cart" type="box" size="0.1 0.05 0.05" mass="1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 0.6" size="0.02" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="1"/>
  </actuator>
</mujoco>
