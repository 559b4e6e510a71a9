# Obstacle avoidance (equations.md §5; the paper's Fig. 10 analog). The operator pushes with
# the largest force they have (push_force = force_limit) straight toward a point beyond the
# circular obstacle of config/guidance.yaml; the potential field U_oa must keep the tip out.
/**:
  ros__parameters:
    loop:
      rate: 1000.0
      duration: 3.0
      controller: passive
      guidance: true
    scenario:
      name: obstacle_push
      description: operator pushes at full force toward a point behind an obstacle; the tip must stay out
      sim:
        substeps: 4
        seed: 5
        sensor_delay: 0
      initial:
        theta: 0.0         # rad: tip (0.55, 0) m, 0.06 m from the obstacle boundary
        x: 0.55            # m
        theta_dot: 0.0
        x_dot: 0.0
      operator:
        model: impedance
        intent: push_toward
        target: [0.80, 0.01]   # m: just off the line through the obstacle centre (0.65, 0)
        push_force: 40.0       # N = force_limit: the strongest push
        force_limit: 40.0      # N
        start_time: 0.0
    guidance:
      enabled_pvfc: false
      enabled_obstacles: true
