# The ETH/UCY leave-one-out benchmark cut to fit an hour on 2 cores (docs/benchmark.md#cost): the same five
# methods, folds and 3 seeds, with half the pool sample (215 episodes per A2C batch and SVF) and 40 MEDIRL / RL
# iterations (the main run's 100) and 4 GAIL iterations (its 8). Not the benchmark's numbers: on the paper's
# protocol these two cuts cost irl_risk about 0.2 of success (docs/benchmark.md#cost has both tables).
# `make benchmark PROFILE=profiles/benchmark_hour.yaml` writes these values into params.yaml (comments kept;
# `git checkout params.yaml` goes back) and runs the benchmark's stages.
benchmark:
  pool_sample: 215
  budget: {irl: 40, gail: 4}
