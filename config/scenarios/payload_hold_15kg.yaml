# Hold the rated payload (arm.rated_payload = 15 kg, a point mass) at full reach: the heaviest
# load the controller's F_E1_hat bound is sized for. The hand holds the handle still; the
# adaptation must learn the load (V_E -> 0) without reaching its projection bound.
# Measured figures: docs/theory.md, "Payload".
/**:
  ros__parameters:
    loop:
      duration: 4.0
      controller: passive
    scenario:
      name: payload_hold_15kg
      description: the operator holds the rated 15 kg payload at full reach
      initial:
        theta: 0.0
        x: 0.9
      operator:
        model: impedance
        intent: hold
      environment:
        payload_mass: 15.0
