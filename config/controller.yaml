# Virtual-coordination controller gains (equations.md §3). ROS 2 parameter file.
/**:
  ros__parameters:
    controller:
      kind: scenario                 # scenario = scenario.sim.controller; passive | baseline | none
      rho: 7.0                       # paper: rendered gain rho + 1 = 8
      M_v: [10.0, 0.0, 0.0, 15.0]    # kg*m^2, kg (parameters.md: diag(3, 6); see docs/design.md)
      shape_gain: [12.0, 0.0, 0.0, 22.5]   # ≈ M_E x 6 1/s
      lambda_p_theta: 1.0e-10        # m^3/(s*Pa) ≈ V_1/(beta tau_p), tau_p ≈ 2 ms
      lambda_p_x: 2.1e-12            # m^3/(s*Pa) ≈ V_m/(beta_e tau_p), tau_p ≈ 3 ms
      sigma: 200.0                   # adaptation gain
      F_E1_bound: [50.0, 50.0]       # N*m, N
      gravity_compensation: true
      pd_filter_tau: 0.003           # s
      limit_virtual_speed: true      # anti-windup at the flow-device limits
      watchdog_timeout: 0.05         # s
