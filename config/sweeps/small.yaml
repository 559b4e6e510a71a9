# A small sweep for the tests and the README: both controllers, two amplification gains,
# nominal and doubled transformer lag, one noise seed; 0.5 s runs. 8 points, seconds to run.
name: small
description: amplification gain x transformer lag, passive vs baseline, amplify_sine 0.5 s
scenario: amplify_sine
duration: 0.5
controllers: [passive, baseline]
seeds: [1]
axes:
  controller.rho: {values: [3.0, 7.0]}
  transformer.tau: {scale: [1.0, 2.0]}   # factors on config/rig.yaml's value
