# Reference rig: a lab-scale 2-DoF hydraulic HPA (plausible values; the paper publishes none).
# ROS 2 parameter file: used by the offline simulator, the plant node (the physics) and the
# controller node (its model of the physics). SI units, gauge pressures. Every key is
# documented with units and range in docs/parameters.md (generated from the schema).
/**:
  ros__parameters:
    arm:
      I_0: 2.0            # kg*m^2
      m0_l0: 4.0          # kg*m
      m_x: 10.0           # kg
      J_m: 1.0e-4         # kg*m^2 (motor + pulley; adds J_m/r_m^2 = 0.0625 kg to reach)
      g: 9.81             # m/s^2
      theta_min: -0.6     # rad
      theta_max: 0.6      # rad
      x_min: 0.4          # m
      x_max: 0.9          # m
      rated_payload: 15.0 # kg at the tip (project choice: 1.8 MPa pitch holding pressure at full reach)
    cylinder:
      A_1: 1.14e-3        # m^2 (1.5 in bore)
      A_2: 0.63e-3        # m^2
      a: 0.15             # m
      b: 0.45             # m
      theta_0: 1.3089969  # rad (75 deg)
      V_10: 1.0e-4        # m^3
      P_T: 3.0e5          # Pa
    motor:
      D_m: 2.0e-6         # m^3/rad (12.6 cc/rev)
      r_m: 0.04           # m
      V_m: 2.0e-5         # m^3
    fluid:
      model: entrained_air
      E_l: 1.5e9          # Pa
      alpha: 0.005
      n: 1.4
      p_atm: 1.01325e5    # Pa
      beta_const: 1.2e9   # Pa (used when model: constant)
      p_vapor_abs: 2.0e3  # Pa absolute
    supply:
      P_s: 7.0e6          # Pa
      P_relief: 1.0e7     # Pa
      # m^3/(s*Pa): 0.6 L/min per 0.1 MPa above cracking, so the transformer's full 5 L/min
      # into a stalled chamber settles 0.83 MPa above P_relief (the former 2e-11, 0.12 L/min
      # per 0.1 MPa, let it reach 14.2 MPa). RK4 stays stable with it up to a 0.37 ms substep
      # (motor side: h beta k / V_m < 2.78); no shipped scenario reaches the cracking pressure
      relief_gain: 1.0e-10
    transformer:
      tau: 0.015          # s: the reference value; stable only with controller.lag_compensation (docs/design.md)
      Q_max: 8.333e-5     # m^3/s (5 L/min)
    valve:
      Q_rated: 1.6667e-4  # m^3/s (10 L/min)
      dp_rated: 7.0e6     # Pa
      omega_n: 628.32     # rad/s (100 Hz, the reference value)
      zeta: 0.7
      dp_min: 2.0e5       # Pa
    friction:
      enabled: true
      cyl_coulomb: 30.0   # N
      cyl_viscous: 800.0  # N*s/m
      motor_coulomb: 0.3  # N*m
      motor_viscous: 0.01 # N*m*s/rad
      v_smooth: 0.002     # m/s
      w_smooth: 0.05      # rad/s
    stops:
      k_theta: 2.0e4      # N*m/rad
      b_theta: 200.0      # N*m*s/rad
      k_x: 5.0e4          # N/m
      b_x: 500.0          # N*s/m
    sensors:
      noise_theta: 1.0e-4     # rad
      noise_x: 1.0e-5         # m
      noise_theta_dot: 2.0e-3 # rad/s
      noise_x_dot: 5.0e-4     # m/s
      noise_pressure: 5.0e3   # Pa
      noise_force: 0.2        # N
      quant_theta: 1.0e-5     # rad
      quant_x: 1.0e-6         # m
      quant_pressure: 1.0e2   # Pa
      quant_force: 1.0e-2     # N
      # input range checks: a sample outside them is rejected and counted (docs/interfaces.md)
      force_range: 500.0      # N: handle load-cell full scale (the operator pushes <= ~100 N)
      travel_margin_theta: 0.1  # rad beyond the pitch stops (stop penetration is ~0.01 rad)
      travel_margin_x: 0.05   # m beyond the reach stops
      speed_margin: 5.0       # x the device-limited speeds (0.6 rad/s pitch, 4.7 m/s reach)
      pressure_margin: 3.0e6  # Pa beyond [p_floor, P_relief]
