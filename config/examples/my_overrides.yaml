# An example overrides file: a ROS 2 parameter file merged after the scenario's files
# (later files win). Use it with any tool or node, e.g.
#   hpa-sim amplify_sine --params-file config/examples/my_overrides.yaml
#   scripts/run_suite.sh amplify_sine -- --params-file config/examples/my_overrides.yaml
# Every key must be a known parameter (docs/parameters.md lists them with units and ranges).
/**:
  ros__parameters:
    controller:
      rho: 5.0          # amplification: the machine adds rho times the operator's force [-]
    loop:
      duration: 3.0   # simulated time [s]
    scenario:
      sim:
        seed: 7         # another sensor-noise realisation
