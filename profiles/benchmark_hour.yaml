# The ETH/UCY leave-one-out benchmark cut to fit an hour on 2 cores (docs/benchmark.md#the-benchmark-in-an-hour):
# the same five methods, folds and 3 seeds, with half the pool sample (215 episodes per A2C batch and SVF) and 30
# MEDIRL / RL iterations of 10 A2C updates each (the main run's: 100 of 6). GAIL keeps its own 10 iterations: at 4
# its policy barely leaves keep-course. Not the benchmark's numbers: docs/benchmark.md#the-benchmark-in-an-hour has
# its time and what it costs in success.
# `make benchmark PROFILE=profiles/benchmark_hour.yaml` writes these values into params.yaml (comments kept;
# `git checkout params.yaml` goes back) and runs the benchmark's stages.
benchmark:
  seeds: [0, 1, 2]           # 3 of the default 5: a quick check; the seed intervals need the 5
  pool_sample: 215
  budget: {irl: 30}
  updates_per_iter: {irl: 10}
