# The ETH/UCY leave-one-out benchmark cut to fit an hour on 2 cores (docs/benchmark.md#cost): the same five
# methods, folds and 3 seeds, with half the pool sample (215 episodes per A2C batch and SVF) and 40 MEDIRL / RL
# iterations (the main run's 100) and 4 GAIL iterations (its 10). 53 min on 2 cores (2026-12-24, ee77f97), not the
# benchmark's numbers: irl_risk's mean success 0.662 against 0.808, gail_risk's 0.200 against 0.540, and rl_risk
# falls below the potential field (docs/benchmark.md#the-benchmark-in-an-hour).
# `make benchmark PROFILE=profiles/benchmark_hour.yaml` writes these values into params.yaml (comments kept;
# `git checkout params.yaml` goes back) and runs the benchmark's stages.
benchmark:
  pool_sample: 215
  budget: {irl: 40, gail: 4}
