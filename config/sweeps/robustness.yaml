# The robustness study of docs/robustness.md as a sweep, extended into a robustness map.
#   hpa-sweep robustness -o sweep-robustness && hpa-sweep-report sweep-robustness/table.parquet
# Device lags and model errors are factors on config/rig.yaml (transformer.tau: {scale: ...},
# controller.model_error.*), so the map follows a retuned rig without editing this file. A
# slower plant device keeps the controller's device model (and its lag compensation) nominal:
# its scale axis moves controller.model_error.transformer_lag / valve_bandwidth inversely.
# Every point: amplify_sine (0.5 Hz sine push on the handle) for 4 s, both controllers,
# the rig's sensor noise with seed 1 unless a case says otherwise.
name: robustness
description: passive controller vs direct-force baseline under noise, delay, device lag, model errors, gains and contact
scenario: amplify_sine
duration: 4.0
controllers: [passive, baseline]
seeds: [1]
blocks:
  # --- the table of hpa_core.robustness.CONDITIONS, case for case ---------------------------
  - name: table
    axes:
      condition:
        cases:
          nominal: &quiet      # exact sensors
            {sensors.noise_theta: 0.0, sensors.noise_x: 0.0, sensors.noise_theta_dot: 0.0,
             sensors.noise_x_dot: 0.0, sensors.noise_pressure: 0.0, sensors.noise_force: 0.0,
             sensors.quant_theta: 0.0, sensors.quant_x: 0.0, sensors.quant_pressure: 0.0,
             sensors.quant_force: 0.0}
          # a 2e5 N/m wall 1 cm beyond the start tip X = 0.58 cos(-0.08) = 0.578 m
          stiff wall: {scenario.sim.sensor_delay: 1, scenario.environment.wall_enabled: true,
                       scenario.environment.wall_point: [0.5881, 0.0],
                       scenario.environment.wall_normal: [-1.0, 0.0],
                       scenario.environment.wall_stiffness: 2.0e5,
                       scenario.environment.wall_damping: 50.0}
          noise: {}
          noise+delay: {scenario.sim.sensor_delay: 1}
          model +20%: {scenario.sim.sensor_delay: 1, controller.model_error.inertia: 1.2,
                       controller.model_error.bulk_modulus: 0.8, controller.model_error.volumes: 1.2}
          model -20%: {scenario.sim.sensor_delay: 1, controller.model_error.inertia: 0.8,
                       controller.model_error.bulk_modulus: 1.2, controller.model_error.volumes: 0.8}
          flow gain +20%: {scenario.sim.sensor_delay: 1, controller.model_error.flow_gain: 1.2}
          flow gain -20%: {scenario.sim.sensor_delay: 1, controller.model_error.flow_gain: 0.8}
          # lag: the PLANT's devices slower; the controller's device model stays nominal
          lag x1.5: {scenario.sim.sensor_delay: 1, transformer.tau: {scale: 1.5},
                     valve.omega_n: {scale: 0.6666666666666666},
                     controller.model_error.transformer_lag: 0.6666666666666666,
                     controller.model_error.valve_bandwidth: 1.5}
          lag x2: {scenario.sim.sensor_delay: 1, transformer.tau: {scale: 2.0},
                   valve.omega_n: {scale: 0.5}, controller.model_error.transformer_lag: 0.5,
                   controller.model_error.valve_bandwidth: 2.0}
          all, lag x1.5, model +20%: {scenario.sim.sensor_delay: 1, transformer.tau: {scale: 1.5},
                                      valve.omega_n: {scale: 0.6666666666666666},
                                      controller.model_error.transformer_lag: 0.6666666666666666,
                                      controller.model_error.valve_bandwidth: 1.5,
                                      controller.model_error.inertia: 1.2,
                                      controller.model_error.bulk_modulus: 0.8,
                                      controller.model_error.volumes: 1.2}
          all, lag x1.5, model -20%: {scenario.sim.sensor_delay: 1, transformer.tau: {scale: 1.5},
                                      valve.omega_n: {scale: 0.6666666666666666},
                                      controller.model_error.transformer_lag: 0.6666666666666666,
                                      controller.model_error.valve_bandwidth: 1.5,
                                      controller.model_error.inertia: 0.8,
                                      controller.model_error.bulk_modulus: 1.2,
                                      controller.model_error.volumes: 0.8}
  # --- the map: sensor delay x transformer lag (the plant's, the controller's model nominal) ----
  - name: delay x lag
    axes:
      scenario.sim.sensor_delay: {values: [0, 1, 2, 4]}
      transformer.tau: {scale: [0.5, 1.0, 1.5, 2.0],
                        with: {controller.model_error.transformer_lag: -1}}
  # --- controller model errors: inertia x flow gain, then bulk modulus x valve lag ----------------
  - name: inertia x flow gain
    set: {scenario.sim.sensor_delay: 1}
    axes:
      controller.model_error.inertia: {linspace: [0.6, 1.4, 5]}
      controller.model_error.flow_gain: {linspace: [0.7, 1.3, 5]}
  - name: bulk modulus x valve lag
    set: {scenario.sim.sensor_delay: 1}
    axes:
      controller.model_error.bulk_modulus: {values: [0.5, 0.8, 1.0, 1.25, 2.0]}
      # the plant's valve bandwidth; the controller's model stays nominal
      valve.omega_n: {scale: [2.0, 1.25, 1.0, 0.8, 0.5],
                      with: {controller.model_error.valve_bandwidth: -1}}
  # --- gains: virtual inertia and amplification, Latin hypercube ------------------------------
  - name: gains
    set: {scenario.sim.sensor_delay: 1}
    axes:
      controller.M_v[0]: {range: [1.5, 12.0]}    # kg m^2 (pitch); reference: 3
      controller.M_v[3]: {range: [3.0, 18.0]}    # kg (reach); reference: 6
      controller.rho: {range: [2.0, 12.0]}
    sampling: {method: lhs, samples: 24, seed: 14}
  # --- contact: operator arm stiffness x wall stiffness -----------------------------------------
  # the person (impedance arm) moves the tip 13 cm toward a point 5 cm inside a wall
  - name: contact
    set: {scenario.sim.sensor_delay: 1, scenario.initial.theta: 0.0, scenario.initial.x: 0.62,
          scenario.operator.model: impedance, scenario.operator.intent: point_to_point,
          scenario.operator.target: [0.75, 0.0], scenario.operator.move_time: 1.5,
          scenario.environment.wall_enabled: true, scenario.environment.wall_point: [0.70, 0.0],
          scenario.environment.wall_normal: [-1.0, 0.0]}
    axes:
      scenario.operator.stiffness: {values: [100.0, 300.0, 1000.0, 3000.0]}
      scenario.environment.wall_stiffness: {logspace: [2.0e4, 2.0e6, 3]}
