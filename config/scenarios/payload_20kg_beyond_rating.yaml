# 20 kg at full reach: beyond the rated 15 kg. F_E1_hat reaches its projection bound
# (F_E1_at_bound_fraction > 0, a WARN in hpa-sim's summary and on /diagnostics), so V_E cannot
# converge and the virtual coordinate drifts; passivity (57) still holds with the allowance.
# Measured figures: docs/theory.md, "Payload".
/**:
  ros__parameters:
    loop:
      duration: 3.0
      controller: passive
    scenario:
      name: payload_20kg_beyond_rating
      description: a 20 kg payload at full reach, beyond the rated 15 kg (WARN expected)
      initial:
        theta: 0.0
        x: 0.9
      operator:
        model: impedance
        intent: hold
      environment:
        payload_mass: 20.0
