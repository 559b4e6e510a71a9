# amplify_sine with controller.friction_feedforward on: the model friction at the virtual
# velocity is added to F_E1_hat (not in the paper; compare the coordination error with
# amplify_sine, docs/design.md "Friction").
/**:
  ros__parameters:
    loop:
      rate: 1000.0
      duration: 6.0
      controller: passive
      guidance: false
    scenario:
      name: amplify_sine_friction_ff
      description: amplify_sine with the controller friction feed-forward on (not in the paper)
      sim:
        substeps: 4
        seed: 1
        sensor_delay: 0
      initial:
        theta: -0.08   # the cosine push oscillates the tip around the workspace centre
        x: 0.58
      operator:
        model: profile
        profile:
          kind: sine
          frame: tip
          amplitude: [1.5, 1.5]
          frequency: 0.5
          phase: [1.5707963, 1.5707963]
          ramp: 0.0
    controller:
      friction_feedforward: true
