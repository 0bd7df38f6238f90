# The ETH/UCY leave-one-out benchmark with every learned method of the main run (train.methods; make benchmark
# trains five by default), at the hour profile's budget (profiles/benchmark_hour.yaml): half the pool sample and 30
# MEDIRL / RL iterations of 10 A2C updates; GAIL and AIRL keep their own iterations. 5 folds x 11 methods x 3 seeds
# = 165 runs; its time: docs/benchmark.md#every-learned-method. The full budget for every method: set
# benchmark.methods alone (docs/benchmark.md#every-learned-method has its cost).
# `make benchmark PROFILE=profiles/benchmark_all.yaml` writes these values into params.yaml (comments kept;
# `git checkout params.yaml` goes back) and runs the benchmark's stages.
benchmark:
  methods: [irl_risk, irl_sam_gc, irl_vasquez_f1_gc, irl_vasquez_f3_gc, rl_risk, irl_risk_ext, irl_risk_ttc, irl_risk_ttc_nc, bc_risk, gail_risk, airl_risk]
  pool_sample: 215
  budget: {irl: 30}
  updates_per_iter: {irl: 10}
