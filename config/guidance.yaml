# Guidance: passive velocity field control (equations.md §4) and obstacle avoidance (§5).
# ROS 2 parameter file, loaded after rig.yaml and controller.yaml; a scenario file may
# override any key. Values from shared/paper/parameters.md. See docs/guidance.md.
/**:
  ros__parameters:
    guidance:
      enabled_pvfc: true
      enabled_obstacles: false
      field: circle                # circle | ellipse | polyline
      direction: 1                 # +1 counter-clockwise in tip (X, Y), -1 clockwise
      v_t: 0.1                     # m/s tangential speed (parameters.md: 0.05 to 0.15)
      k_r: 3.0                     # 1/s radial convergence gain (parameters.md: 2 to 5)
      core_radius: 0.001           # m, regularises u_r = e/sqrt(r^2 + eps^2) at the centre
      circle:
        centre: [0.64063, 0.10997] # m: tip of x = 0.65 m, theta = 0.17 rad
        radius: 0.1                # m
      ellipse:
        centre: [0.64063, 0.10997] # m
        semi_axes: [0.14, 0.08]    # m
        angle: 0.0                 # rad
      polyline:
        vertices: [0.56, 0.03, 0.72, 0.03, 0.72, 0.19, 0.56, 0.19]   # m, closed
        smoothing: 0.02            # m, Gaussian kernel width
      M_F: 0.5                     # kg*m^2 virtual flywheel
      E_bar: 0.0                   # J; 0: E_bar_factor x max(1/2 V^T M_L V) over the joint travel
      E_bar_factor: 1.5
      gamma: 0.0                   # 1/(J*s); 0: gamma_rate / (4 E_bar)
      gamma_rate: 5.0              # 1/s = 4 gamma E_bar (parameters.md: 2 to 10)
      grid_points: 41              # per joint axis, for the E_bar check
      flywheel_init: matched       # matched | zero | charged
      # obstacles, flat rows of [X m, Y m, radius m, strength J, decay m, range m]
      obstacles: [0.65, 0.0, 0.04, 40.0, 0.02, 0.1]
      min_clearance: 1.0e-4        # m
