# The operator pushes the handle with a 0.5 Hz sine in both tip directions; free motion.
# Shows amplification by rho + 1 and velocity coordination (the paper's Figs. 6-7 analog).
/**:
  ros__parameters:
    loop:
      rate: 1000.0
      duration: 6.0
      controller: passive
      guidance: false
    scenario:
      name: amplify_sine
      description: operator pushes a 0.5 Hz sine on the handle, free motion, rho = 7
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
