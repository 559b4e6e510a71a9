# Lift a 10 kg payload (a rigid body held at the tip: point mass and 0.05 kg*m^2 of its own
# inertia, in the plant's M_p, C_p, G_p; unknown to the controller, whose F_E1_hat adapts to
# it). The hand raises the tip by 0.15 m in 2 s (minimum-jerk intent), then holds it.
# Measured figures: docs/theory.md, "Payload".
/**:
  ros__parameters:
    loop:
      duration: 6.0
      controller: passive
    scenario:
      name: payload_lift_10kg
      description: the operator lifts a 10 kg payload 0.15 m in 2 s and holds it
      initial:
        theta: 0.0
        x: 0.7
      operator:
        model: impedance
        intent: point_to_point
        target: [0.6830, 0.1500]  # m: tip 0.15 m higher, x = 0.699 m
        move_time: 2.0
        start_time: 0.5
      environment:
        payload_mass: 10.0
        payload_inertia: 0.05
