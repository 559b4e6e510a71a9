rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 999000000
  starting_time:
    nanoseconds_since_epoch: 0
  message_count: 6000
  topics_with_message_count:
    - topic_metadata:
        name: /hpa/joint_states
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1000
    - topic_metadata:
        name: /hpa/pressures
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1000
    - topic_metadata:
        name: /hpa/handle_wrench
        type: geometry_msgs/msg/WrenchStamped
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
      message_count: 1000
    - topic_metadata:
        name: /hpa/controller_state
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1000
    - topic_metadata:
        name: /hpa/flow_command
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1000
    - topic_metadata:
        name: /hpa/sim/ground_truth
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1000
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
    - amplify_sine_1s_0.mcap
  files:
    - path: amplify_sine_1s_0.mcap
      starting_time:
        nanoseconds_since_epoch: 0
      duration:
        nanoseconds: 999000000
      message_count: 6000
  custom_data:
    hpa.parameters: "/hpa/controller:\n  ros__parameters:\n    arm: {I_0: 2.0, J_m: 0.0001, g: 9.81, m0_l0: 4.0, m_x: 10.0, rated_payload: 15.0, theta_max: 0.6,\n      theta_min: -0.6, x_max: 0.9, x_min: 0.4}\n    autostart: false\n    controller:\n      F_E1_margin: 1.5\n      M_v: [3.0, 0.0, 0.0, 6.0]\n      delay_margin: 0.0015\n      friction_feedforward: false\n      gravity_compensation: true\n      guidance_source: ''\n      kind: scenario\n      lag_comp_max_gain_theta: 8.0\n      lag_comp_max_gain_x: 32.0\n      lag_compensation: true\n      lambda_p_theta: 1.0e-10\n      lambda_p_x: 1.5e-12\n      limit_virtual_speed: true\n      model_error: {bulk_modulus: 1.0, flow_gain: 1.0, inertia: 1.0, transformer_lag: 1.0, valve_bandwidth: 1.0,\n        volumes: 1.0}\n      passivity_layer: {damping_rate: 450.0, enabled: true, environment_gain: 300.0, initial_energy: 0.05,\n        threshold: 0.04}\n      pd_filter_tau: 0.003\n      rho: 7.0\n      sensor_source: ''\n      shape_gain: [40.0, 0.0, 0.0, 75.0]\n      sigma: 2000.0\n      source_check_period: 0.02\n      virtual_speed_fraction: 1.0\n      watchdog_timeout: 0.05\n    cylinder: {A_1: 0.00114, A_2: 0.00063, P_T: 300000.0, V_10: 0.0001, a: 0.15, b: 0.45, theta_0: 1.3089969}\n    fluid: {E_l: 1500000000.0, alpha: 0.005, beta_const: 1200000000.0, model: entrained_air, n: 1.4, p_atm: 101325.0,\n      p_vapor_abs: 2000.0}\n    friction: {cyl_coulomb: 30.0, cyl_viscous: 800.0, enabled: true, motor_coulomb: 0.3, motor_viscous: 0.01,\n      v_smooth: 0.002, w_smooth: 0.05}\n    motor: {D_m: 2.0e-06, V_m: 2.0e-05, r_m: 0.04}\n    safety: {change_envelope: 0.0}\n    scenario:\n      description: operator pushes a 0.5 Hz sine on the handle, free motion, rho = 7\n      environment:\n        external:\n          amplitude: [0.0, 0.0]\n          components: 8\n          f0: 0.1\n          f1: 2.0\n          frame: tip\n          frequency: 0.5\n          kind: none\n          offset: [0.0, 0.0]\n          phase: [0.0, 0.0]\n          ramp: 0.0\n          seed: 0\n          t_end: 1000000000.0\n          t_start: 0.0\n        payload_inertia: 0.0\n        payload_mass: 0.0\n        wall_damping: 50.0\n        wall_enabled: false\n        wall_normal: [-1.0, 0.0]\n        wall_point: [0.8, 0.0]\n        wall_stiffness: 20000.0\n      initial: {P_m1: 3500000.0, P_m2: 3500000.0, P_theta: 1000000.0, equilibrium_pressures: true, theta: -0.08,\n        theta_dot: 0.0, x: 0.58, x_dot: 0.0}\n      name: amplify_sine\n      operator:\n        circle_centre: [0.64, 0.11]\n        circle_period: 6.0\n        circle_radius: 0.1\n        damping: 30.0\n        force_limit: 40.0\n        grip_damping: 100.0\n        grip_stiffness: 20000.0\n        intent: hold\n        mass: 2.0\n        model: profile\n        move_time: 2.0\n        profile:\n          amplitude: [1.5, 1.5]\n          components: 8\n          f0: 0.1\n          f1: 2.0\n          frame: tip\n          frequency: 0.5\n          kind: sine\n          offset: [0.0, 0.0]\n          phase: [1.5707963, 1.5707963]\n          ramp: 0.0\n          seed: 0\n          t_end: 1000000000.0\n          t_start: 0.0\n        push_force: 10.0\n        start_time: 0.0\n        stiffness: 300.0\n        target: [0.65, 0.11]\n      sim: {control_rate: 1000.0, controller: passive, delay_burst: 0.0, delay_burst_extra: 2, delay_burst_length: 20,\n        delay_drop: 0.0, delay_jitter: 0.0, delay_seed: 0, duration: 1.0, guidance: false, seed: 1, sensor_delay: 0,\n        substeps: 4}\n    sensors: {force_range: 500.0, noise_force: 0.2, noise_pressure: 5000.0, noise_theta: 0.0001, noise_theta_dot: 0.002,\n      noise_x: 1.0e-05, noise_x_dot: 0.0005, pressure_margin: 3000000.0, quant_force: 0.01, quant_pressure: 100.0,\n      quant_theta: 1.0e-05, quant_x: 1.0e-06, speed_margin: 5.0, travel_margin_theta: 0.1, travel_margin_x: 0.05}\n    start_type_description_service: true\n    stops: {b_theta: 200.0, b_x: 500.0, k_theta: 20000.0, k_x: 50000.0}\n    supply: {P_relief: 10000000.0, P_s: 7000000.0, relief_gain: 1.0e-10}\n    timing: {diagnostics_period: 1.0, future_tolerance: 0.02, guidance_loss_periods: 10, max_input_age: 0.5,\n      mode: lockstep}\n    transformer: {Q_max: 8.333e-05, tau: 0.015}\n    use_sim_time: true\n    valve: {Q_rated: 0.00016667, dp_min: 200000.0, dp_rated: 7000000.0, omega_n: 628.32, zeta: 0.7}\n/hpa/plant:\n  ros__parameters:\n    arm: {I_0: 2.0, J_m: 0.0001, g: 9.81, m0_l0: 4.0, m_x: 10.0, rated_payload: 15.0, theta_max: 0.6,\n      theta_min: -0.6, x_max: 0.9, x_min: 0.4}\n    autostart: false\n    cylinder: {A_1: 0.00114, A_2: 0.00063, P_T: 300000.0, V_10: 0.0001, a: 0.15, b: 0.45, theta_0: 1.3089969}\n    fluid: {E_l: 1500000000.0, alpha: 0.005, beta_const: 1200000000.0, model: entrained_air, n: 1.4, p_atm: 101325.0,\n      p_vapor_abs: 2000.0}\n    friction: {cyl_coulomb: 30.0, cyl_viscous: 800.0, enabled: true, motor_coulomb: 0.3, motor_viscous: 0.01,\n      v_smooth: 0.002, w_smooth: 0.05}\n    motor: {D_m: 2.0e-06, V_m: 2.0e-05, r_m: 0.04}\n    plant: {command_reject_factor: 2.0, command_source: /hpa/controller, command_timeout: 0.05, exit_at_end: true,\n      ground_truth: true, in_process: false, marker_rate: 20.0, resend_timeout: 0.5, slow_clock: false,\n      source_check_period: 0.02, start_timeout: 60.0, trajectory_csv: '', wait_subscribers: 2, wait_truth_subscribers: 1}\n    safety: {change_envelope: 0.0}\n    scenario:\n      description: operator pushes a 0.5 Hz sine on the handle, free motion, rho = 7\n      environment:\n        external:\n          amplitude: [0.0, 0.0]\n          components: 8\n          f0: 0.1\n          f1: 2.0\n          frame: tip\n          frequency: 0.5\n          kind: none\n          offset: [0.0, 0.0]\n          phase: [0.0, 0.0]\n          ramp: 0.0\n          seed: 0\n          t_end: 1000000000.0\n          t_start: 0.0\n        payload_inertia: 0.0\n        payload_mass: 0.0\n        wall_damping: 50.0\n        wall_enabled: false\n        wall_normal: [-1.0, 0.0]\n        wall_point: [0.8, 0.0]\n        wall_stiffness: 20000.0\n      initial: {P_m1: 3500000.0, P_m2: 3500000.0, P_theta: 1000000.0, equilibrium_pressures: true, theta: -0.08,\n        theta_dot: 0.0, x: 0.58, x_dot: 0.0}\n      name: amplify_sine\n      operator:\n        circle_centre: [0.64, 0.11]\n        circle_period: 6.0\n        circle_radius: 0.1\n        damping: 30.0\n        force_limit: 40.0\n        grip_damping: 100.0\n        grip_stiffness: 20000.0\n        intent: hold\n        mass: 2.0\n        model: profile\n        move_time: 2.0\n        profile:\n          amplitude: [1.5, 1.5]\n          components: 8\n          f0: 0.1\n          f1: 2.0\n          frame: tip\n          frequency: 0.5\n          kind: sine\n          offset: [0.0, 0.0]\n          phase: [1.5707963, 1.5707963]\n          ramp: 0.0\n          seed: 0\n          t_end: 1000000000.0\n          t_start: 0.0\n        push_force: 10.0\n        start_time: 0.0\n        stiffness: 300.0\n        target: [0.65, 0.11]\n      sim: {control_rate: 1000.0, controller: passive, delay_burst: 0.0, delay_burst_extra: 2, delay_burst_length: 20,\n        delay_drop: 0.0, delay_jitter: 0.0, delay_seed: 0, duration: 1.0, guidance: false, seed: 1, sensor_delay: 0,\n        substeps: 4}\n    sensors: {force_range: 500.0, noise_force: 0.2, noise_pressure: 5000.0, noise_theta: 0.0001, noise_theta_dot: 0.002,\n      noise_x: 1.0e-05, noise_x_dot: 0.0005, pressure_margin: 3000000.0, quant_force: 0.01, quant_pressure: 100.0,\n      quant_theta: 1.0e-05, quant_x: 1.0e-06, speed_margin: 5.0, travel_margin_theta: 0.1, travel_margin_x: 0.05}\n    start_type_description_service: true\n    stops: {b_theta: 200.0, b_x: 500.0, k_theta: 20000.0, k_x: 50000.0}\n    supply: {P_relief: 10000000.0, P_s: 7000000.0, relief_gain: 1.0e-10}\n    timing: {diagnostics_period: 1.0, future_tolerance: 0.02, guidance_loss_periods: 10, max_input_age: 0.5,\n      mode: lockstep}\n    transformer: {Q_max: 8.333e-05, tau: 0.015}\n    use_sim_time: false\n    valve: {Q_rated: 0.00016667, dp_min: 200000.0, dp_rated: 7000000.0, omega_n: 628.32, zeta: 0.7}\n"
  ros_distro: jazzy
