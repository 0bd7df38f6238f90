# The paper's protocol (Konar, Baghi & Dudek 2021, Sec. V): 21 seeds x the four IRL feature sets and the RL
# baseline, every baseline (deciding every frame, and on the learned policies' schedule), trained on students003
# and evaluated on students001, zara and students003 (the defaults). `make repro PROFILE=profiles/paper.yaml`
# writes these values into params.yaml (comments kept; `git checkout params.yaml` goes back) and runs the
# pipeline; docs/experiments.md has its timing.
train:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
  methods: [irl_risk, irl_sam_gc, irl_vasquez_f1_gc, irl_vasquez_f3_gc, rl_risk]
features:
  sets: [risk, sam_gc, vasquez_f1_gc, vasquez_f3_gc]
record:
  # Every episode of seeds 0-2 (each pedestrian can be watched for every method, ~1 GB) rather than of all
  # 21 (~4.4 GB); every seed's episodes are in episodes.parquet and metrics.json either way.
  episodes: all
  seeds: [0, 1, 2]
