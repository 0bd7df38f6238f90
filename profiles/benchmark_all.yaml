# The ETH/UCY leave-one-out benchmark with every learned method of the main run (train.methods; make benchmark
# trains five by default; docs/benchmark.md):
# `make benchmark PROFILE=profiles/benchmark_all.yaml` writes these values into params.yaml (comments kept;
# `git checkout params.yaml` goes back) and runs the benchmark's stages. 5 folds x 11 methods x 3 seeds = 165 runs (not timed end to end: its runs' measured cost makes it about 5 h on 2 cores, docs/benchmark.md#every-learned-method).
benchmark:
  methods: [irl_risk, irl_sam_gc, irl_vasquez_f1_gc, irl_vasquez_f3_gc, rl_risk, irl_risk_ext, irl_risk_ttc, irl_risk_ttc_nc, bc_risk, gail_risk, airl_risk]
