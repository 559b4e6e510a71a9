# The throughput benchmark of docs/benchmarks.md (scripts/bench_sweep.py): 200 short points,
# both controllers x 5 amplification gains x 4 transformer lags x 5 noise seeds, 0.5 s each.
name: bench
description: 200 short points for the pool-versus-serial throughput benchmark
scenario: amplify_sine
duration: 0.5
controllers: [passive, baseline]
seeds: [1, 2, 3, 4, 5]
axes:
  controller.rho: {values: [3.0, 5.0, 7.0, 9.0, 11.0]}
  transformer.tau: {scale: [1.0, 1.5, 2.0, 3.0]}
