# socialnav pipeline: fetch → parse → features → train → select → evaluate → report.
# Every path lives here and reaches the code as an argument (the layout: socialnav/artifacts/).
# No value of params.yaml is pasted into a cmd (a shell runs it, and `dvc repro -s` skips validate): a stage
# of a foreach / matrix spells its key as '{dataset}', '{method}', '{seed}', '{feature_set}', which the
# socialnav CLI fills in from $DVC_STAGE (the stage's address) after checking it against the name rule.
# Each stage declares the package code it can execute (written by `socialnav dvc-deps` from the
# imports of pipeline/<command>.py; tests/pipeline/test_dvc_deps.py fails while they are stale) and
# exactly the params it reads, so a change reruns what it must. Every output is cached, so `dvc push` / `dvc pull`
# (default remote: ../socialnav-dvc-remote, beside the clone) share and restore all of it.
stages:
  validate:   # every key of params.yaml: a bad file stops `dvc repro` before any stage runs
    cmd: socialnav validate --out data/params.valid
    deps:
      - pipeline/validate.py
      - socialnav/__init__.py
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/errors.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/params.py
    params:
      - params.yaml:
    outs:
      - data/params.valid

  fetch:
    cmd: socialnav fetch --out data/raw
    deps:
      - data/params.valid
      - pipeline/fetch.py
      - socialnav/__init__.py
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/fetch.py
      - socialnav/errors.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/params.py
    params:
      - data.scenes
      - data.download
    outs:
      - data/raw

  parse:
    cmd: socialnav parse --raw data/raw --out data/scenes
    deps:
      - data/raw
      - pipeline/parse.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/fetch.py
      - socialnav/data/interpolate.py
      - socialnav/data/scene.py
      - socialnav/data/sources.py
      - socialnav/data/text_formats.py
      - socialnav/data/vsp.py
      - socialnav/errors.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/params.py
      - socialnav/stages.py
    params:
      - data
    outs:
      - data/scenes

  dataset:
    foreach: ${eval.datasets}
    do:
      cmd: socialnav dataset --name '{dataset}' --scenes data/scenes --out 'data/datasets/{dataset}'
      deps:
        - data/scenes
        - pipeline/dataset.py
        - socialnav/__init__.py
        - socialnav/artifacts
        - socialnav/config
        - socialnav/control/params.py
        - socialnav/data/scene.py
        - socialnav/errors.py
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/params.py
        - socialnav/stages.py
      params:
        - eval.datasets.${key}
      outs:
        - data/datasets/${key}

  features:
    foreach: ${features.sets}
    do:
      cmd: socialnav features --feature-set '{feature_set}' --scenes data/scenes --out 'data/features/{feature_set}'
      deps:
        - data/scenes
        - pipeline/features.py
        - socialnav/__init__.py
        - socialnav/artifacts
        - socialnav/config
        - socialnav/control/params.py
        - socialnav/data/scene.py
        - socialnav/demos
        - socialnav/env/actions.py
        - socialnav/env/kernels.py
        - socialnav/env/replay.py
        - socialnav/errors.py
        - socialnav/features
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/params.py
        - socialnav/stages.py
      params:
        - env
        - features
      outs:
        - data/features/${item}

  method_params:   # per learned method, the params its runs read: a gail.* change reruns gail's train stages only
    cmd: socialnav method-params --out data/method_params
    deps:
      - data/params.valid
      - pipeline/method_params.py
      - socialnav/__init__.py
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/errors.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/params.py
    params:   # features.* but sets and scenes (they choose what is computed, not what a run reads)
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - irl
      - rl
      - bc     # bc_*'s trainer; irl is MEDIRL's and rl_risk's (socialnav/methods.py TRAINERS)
      - gail
      - airl
      - train.methods
      - train.scenes
      - train.max_peds
      - train.device
      - train.num_threads   # torch threads: another number gives other checkpoint bytes (reductions in another order)
      - train.demonstrations
      - train.pool_sample
    outs:
      - data/method_params

  train:
    matrix:
      method: ${train.methods}
      seed: ${train.seeds}
    cmd: >-
      socialnav train --method '{method}' --seed '{seed}' --scenes data/scenes
      --features data/features --out 'data/models/{method}/seeds/seed_{seed}'
      --timings 'data/timings/train/{method}/seed_{seed}.json' --method-params 'data/method_params/{method}.json'
    deps:   # no params: its method's values arrive through data/method_params/<method>.json
      - data/method_params/${item.method}.json
      - data/features   # pins each training scene's parquet by sha256 (train checks it), so not data/scenes
      - pipeline/train.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/demos
      - socialnav/env/actions.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il
      - socialnav/io
      - socialnav/irl/medirl.py
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl
      - socialnav/runs.py
      - socialnav/stages.py
      - socialnav/training
    outs:
      - data/models/${item.method}/seeds/seed_${item.seed}/checkpoints:
          persist: true   # an interrupted run resumes from its last checkpoint
      - data/models/${item.method}/seeds/seed_${item.seed}/run.json
      - data/timings/train/${item.method}/seed_${item.seed}.json:   # outside the run folder: nothing downstream
          persist: true                                             # reruns because a run took longer
    plots:
      - data/models/${item.method}/seeds/seed_${item.seed}/history.tsv:
          x: iteration
          y: svf_diff

  select:
    foreach: ${train.methods}
    do:
      cmd: >-
        socialnav select --method '{method}' --runs 'data/models/{method}/seeds'
        --out 'data/models/{method}/selected.json'
      deps:
        - data/models/${item}/seeds
        - pipeline/select.py
        - socialnav/__init__.py
        - socialnav/artifacts
        - socialnav/config
        - socialnav/control/params.py
        - socialnav/data/scene.py
        - socialnav/env/actions.py
        - socialnav/errors.py
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/checkpoint.py
        - socialnav/rl/networks.py
        - socialnav/rl/params.py
        - socialnav/selection
        - socialnav/stages.py
      params:
        - train.seeds
        - train.select_by
      outs:
        - data/models/${item}/selected.json

  evaluate_learned:
    matrix:
      method: ${train.methods}
      dataset: ${eval.datasets}
    cmd: >-
      socialnav evaluate --method '{method}' --dataset '{dataset}' --scenes 'data/datasets/{dataset}'
      --selection 'data/models/{method}/selected.json' --runs 'data/models/{method}/seeds'
      --out 'data/eval/{method}/{dataset}' --recordings 'data/recordings/{method}/{dataset}'
    deps:
      - data/datasets/${item.dataset}
      - data/models/${item.method}/selected.json
      - data/models/${item.method}/seeds
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # eval.* but datasets (only this one's scenes) and baselines; features.* but sets and scenes
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - eval.datasets.${item.dataset}
      - eval.drift_segments
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - record
      - train.seeds
      - train.device
    outs:
      - data/eval/${item.method}/${item.dataset}/episodes.parquet
      - data/recordings/${item.method}/${item.dataset}
    metrics:
      - data/eval/${item.method}/${item.dataset}/metrics.json

  evaluate_baseline:
    matrix:
      method: ${eval.baselines}
      dataset: ${eval.datasets}
    cmd: >-
      socialnav evaluate --method '{method}' --dataset '{dataset}' --scenes 'data/datasets/{dataset}'
      --out 'data/eval/{method}/{dataset}' --recordings 'data/recordings/{method}/{dataset}'
    deps:
      - data/datasets/${item.dataset}
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # eval.* but datasets (only this one's scenes) and baselines; features.* but sets and scenes
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - baselines
      - eval.datasets.${item.dataset}
      - eval.drift_segments
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - record
    outs:
      - data/eval/${item.method}/${item.dataset}/episodes.parquet
      - data/recordings/${item.method}/${item.dataset}
    metrics:
      - data/eval/${item.method}/${item.dataset}/metrics.json

  compare_learned:   # every learned method against each crowd of eval.compare_crowds (the reactive one by default)
    matrix:
      method: ${train.methods}
      dataset: ${eval.datasets}
      crowd: ${eval.compare_crowds}
    cmd: >-
      socialnav evaluate --method '{method}' --dataset '{dataset}' --scenes 'data/datasets/{dataset}'
      --selection 'data/models/{method}/selected.json' --runs 'data/models/{method}/seeds'
      --out 'data/eval/{method}/{dataset}/crowd_{crowd}' --crowd '{crowd}'
    deps:
      - data/datasets/${item.dataset}
      - data/models/${item.method}/selected.json
      - data/models/${item.method}/seeds
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # as its evaluate stage's, less what a comparison does not read (drift, eval.crowd, recordings)
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - eval.datasets.${item.dataset}
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - train.seeds
      - train.device
    outs:
      - data/eval/${item.method}/${item.dataset}/crowd_${item.crowd}/episodes.parquet
    metrics:
      - data/eval/${item.method}/${item.dataset}/crowd_${item.crowd}/metrics.json

  compare_baseline:   # the same for the baselines: the report sets both protocols side by side
    matrix:
      method: ${eval.baselines}
      dataset: ${eval.datasets}
      crowd: ${eval.compare_crowds}
    cmd: >-
      socialnav evaluate --method '{method}' --dataset '{dataset}' --scenes 'data/datasets/{dataset}'
      --out 'data/eval/{method}/{dataset}/crowd_{crowd}' --crowd '{crowd}'
    deps:
      - data/datasets/${item.dataset}
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # as its evaluate stage's, less what a comparison does not read (drift, eval.crowd, recordings)
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - baselines
      - eval.datasets.${item.dataset}
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
    outs:
      - data/eval/${item.method}/${item.dataset}/crowd_${item.crowd}/episodes.parquet
    metrics:
      - data/eval/${item.method}/${item.dataset}/crowd_${item.crowd}/metrics.json

  record_scenes:   # the scene layer: each scene's replayed crowd, once, shared by every episode recording
    foreach: ${eval.datasets}
    do:
      cmd: >-
        socialnav record --scene-layer --dataset '{dataset}' --scenes 'data/datasets/{dataset}'
        --out 'data/recordings/scenes/{dataset}'
      deps:
        - data/datasets/${key}
        - pipeline/record.py
        - socialnav/__init__.py
        - socialnav/artifacts
        - socialnav/config
        - socialnav/control
        - socialnav/data/scene.py
        - socialnav/env/actions.py
        - socialnav/env/crowd.py
        - socialnav/env/kernels.py
        - socialnav/env/replay.py
        - socialnav/errors.py
        - socialnav/eval/evaluate.py
        - socialnav/eval/metrics.py
        - socialnav/eval/outcome.py
        - socialnav/eval/rollout.py
        - socialnav/eval/shared.py
        - socialnav/eval/stats.py
        - socialnav/eval/trace.py
        - socialnav/features
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/acting.py
        - socialnav/rl/checkpoint.py
        - socialnav/rl/networks.py
        - socialnav/rl/params.py
        - socialnav/selection/checked.py
        - socialnav/stages.py
        - socialnav/viz/arrow.py
        - socialnav/viz/episode.py
        - socialnav/viz/layout.py
        - socialnav/viz/rrd.py
        - socialnav/viz/scene_layer.py
      params:
        - env.ped_radius
        - eval.datasets.${key}
      outs:
        - data/recordings/scenes/${key}

  reward_probe:   # every learned reward on the demonstrations of eval.datasets, by time to contact and φ_R risk
    cmd: socialnav reward-probe --models data/models --scenes data/scenes --out data/reward_probe.json
    deps:
      - data/models
      - data/scenes
      - pipeline/reward_probe.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/demos/svf.py
      - socialnav/env/actions.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/irl/reward_probe.py
      - socialnav/methods.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
    params:
      - data.fps
      - env
      - features
      - train.methods
      - train.seeds
      - train.num_threads
      - eval.datasets
      - eval.max_peds
    outs:
      - data/reward_probe.json

  report:
    cmd: >-
      socialnav report --eval data/eval --models data/models --recordings data/recordings
      --scenes data/scenes --reward-probe data/reward_probe.json --out reports
    deps:
      - data/eval   # with the comparisons' crowd_<crowd>/ folders
      - data/models
      - data/reward_probe.json
      - data/recordings
      - data/scenes
      - pipeline/report.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/errors.py
      - socialnav/eval/paired.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/report/__init__.py
      - socialnav/report/build.py
      - socialnav/report/claims.py
      - socialnav/report/figures.py
      - socialnav/report/markdown.py
      - socialnav/report/recordings.py
      - socialnav/report/results.py
      - socialnav/report/reward_probe.py
      - socialnav/report/seeds.py
      - socialnav/report/summary.py
      - socialnav/report/tables.py
      - socialnav/rl/params.py
      - socialnav/stages.py
    params:   # every section: the report prints the params hash of the whole file
      - data
      - env
      - features
      - irl
      - rl
      - bc
      - gail
      - airl
      - train
      - baselines
      - eval
      - record
      - report
    outs:
      - reports/report.md
      - reports/summary.md   # README's results table (socialnav readme copies it between README's markers)
      - reports/figures
      - reports/plots
    metrics:
      - reports/metrics.json

  # The ETH/UCY leave-one-out benchmark (make benchmark; docs/benchmark.md): the stages above on a fold axis. A fold's
  # commands take --fold, which reads params.yaml as the fold sees it (socialnav.config.Params.fold: its training
  # scenes, benchmark.methods / seeds / pool_sample, its test scenes as one dataset); data/scenes and data/features
  # are shared by every fold. No drift, ADE/FDE or recordings: outcomes and the per-episode metrics.
  bench_dataset:
    foreach: ${benchmark.folds}
    do:
      cmd: socialnav dataset --fold '{fold}' --name '{fold}' --scenes data/scenes --out 'data/benchmark/{fold}/dataset'
      deps:
        - data/scenes
        - pipeline/dataset.py
        - socialnav/__init__.py
        - socialnav/artifacts
        - socialnav/config
        - socialnav/control/params.py
        - socialnav/data/scene.py
        - socialnav/errors.py
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/params.py
        - socialnav/stages.py
      params:
        - benchmark.folds.${key}.test
      outs:
        - data/benchmark/${key}/dataset

  bench_method_params:
    foreach: ${benchmark.folds}
    do:
      cmd: socialnav method-params --fold '{fold}' --out 'data/benchmark/{fold}/method_params'
      deps:
        - data/params.valid
        - pipeline/method_params.py
        - socialnav/__init__.py
        - socialnav/config
        - socialnav/control/params.py
        - socialnav/errors.py
        - socialnav/floatpath.py
        - socialnav/il/params.py
        - socialnav/io
        - socialnav/irl/params.py
        - socialnav/methods.py
        - socialnav/rl/params.py
      params:   # as method_params', with the fold's training scenes and the benchmark's methods, pool sample and budgets
        - env
        - features.r1
        - features.r2
        - features.tau
        - features.intimate
        - features.speed_eps
        - features.count_cap
        - features.sf_a
        - features.sf_b
        - features.sf_lambda
        - features.sf_threshold
        - features.terminal_features
        - irl
        - rl
        - bc
        - gail
        - airl
        - train.max_peds
        - train.device
        - train.num_threads
        - train.demonstrations
        - benchmark.folds.${key}.train
        - benchmark.methods
        - benchmark.pool_sample
        - benchmark.budget
      outs:
        - data/benchmark/${key}/method_params

  bench_train:
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.methods}
      seed: ${benchmark.seeds}
    cmd: >-
      socialnav train --fold '{fold}' --method '{method}' --seed '{seed}' --scenes data/scenes
      --features data/features --out 'data/benchmark/{fold}/models/{method}/seeds/seed_{seed}'
      --timings 'data/timings/benchmark/{fold}/{method}/seed_{seed}.json'
      --method-params 'data/benchmark/{fold}/method_params/{method}.json'
    deps:
      - data/benchmark/${item.fold}/method_params/${item.method}.json
      - data/features
      - pipeline/train.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/demos
      - socialnav/env/actions.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il
      - socialnav/io
      - socialnav/irl/medirl.py
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl
      - socialnav/runs.py
      - socialnav/stages.py
      - socialnav/training
    outs:
      - data/benchmark/${item.fold}/models/${item.method}/seeds/seed_${item.seed}/checkpoints:
          persist: true
      - data/benchmark/${item.fold}/models/${item.method}/seeds/seed_${item.seed}/run.json
      - data/timings/benchmark/${item.fold}/${item.method}/seed_${item.seed}.json:
          persist: true

  bench_select:
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.methods}
    cmd: >-
      socialnav select --fold '{fold}' --method '{method}' --runs 'data/benchmark/{fold}/models/{method}/seeds'
      --out 'data/benchmark/{fold}/models/{method}/selected.json'
    deps:
      - data/benchmark/${item.fold}/models/${item.method}/seeds
      - pipeline/select.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/errors.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection
      - socialnav/stages.py
    params:
      - benchmark.seeds
      - train.select_by
    outs:
      - data/benchmark/${item.fold}/models/${item.method}/selected.json

  bench_evaluate_learned:
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.methods}
    cmd: >-
      socialnav evaluate --fold '{fold}' --method '{method}' --dataset '{fold}'
      --scenes 'data/benchmark/{fold}/dataset' --selection 'data/benchmark/{fold}/models/{method}/selected.json'
      --runs 'data/benchmark/{fold}/models/{method}/seeds' --out 'data/benchmark_eval/{fold}/{method}'
    deps:
      - data/benchmark/${item.fold}/dataset
      - data/benchmark/${item.fold}/models/${item.method}/selected.json
      - data/benchmark/${item.fold}/models/${item.method}/seeds
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # as evaluate_learned's, less drift and recordings; the fold's test scenes and the benchmark's seeds
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - train.device
      - benchmark.folds.${item.fold}.test
      - benchmark.seeds
    outs:
      - data/benchmark_eval/${item.fold}/${item.method}/episodes.parquet
    metrics:
      - data/benchmark_eval/${item.fold}/${item.method}/metrics.json

  bench_evaluate_baseline:
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.baselines}
    cmd: >-
      socialnav evaluate --fold '{fold}' --method '{method}' --dataset '{fold}'
      --scenes 'data/benchmark/{fold}/dataset' --out 'data/benchmark_eval/{fold}/{method}'
    deps:
      - data/benchmark/${item.fold}/dataset
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - baselines
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - benchmark.folds.${item.fold}.test
    outs:
      - data/benchmark_eval/${item.fold}/${item.method}/episodes.parquet
    metrics:
      - data/benchmark_eval/${item.fold}/${item.method}/metrics.json

  bench_compare_learned:   # every fold's learned methods against each crowd of eval.compare_crowds, as compare_learned
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.methods}
      crowd: ${eval.compare_crowds}
    cmd: >-
      socialnav evaluate --fold '{fold}' --method '{method}' --dataset '{fold}'
      --scenes 'data/benchmark/{fold}/dataset' --selection 'data/benchmark/{fold}/models/{method}/selected.json'
      --runs 'data/benchmark/{fold}/models/{method}/seeds' --out 'data/benchmark_eval/{fold}/{method}/crowd_{crowd}' --crowd '{crowd}'
    deps:
      - data/benchmark/${item.fold}/dataset
      - data/benchmark/${item.fold}/models/${item.method}/selected.json
      - data/benchmark/${item.fold}/models/${item.method}/seeds
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:   # as bench_evaluate_learned's, less eval.crowd (the comparison's crowd is its own)
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - train.device
      - benchmark.folds.${item.fold}.test
      - benchmark.seeds
    outs:
      - data/benchmark_eval/${item.fold}/${item.method}/crowd_${item.crowd}/episodes.parquet
    metrics:
      - data/benchmark_eval/${item.fold}/${item.method}/crowd_${item.crowd}/metrics.json

  bench_compare_baseline:   # the same for the baselines: benchmark.md sets both protocols side by side
    matrix:
      fold: ${benchmark.folds}
      method: ${benchmark.baselines}
      crowd: ${eval.compare_crowds}
    cmd: >-
      socialnav evaluate --fold '{fold}' --method '{method}' --dataset '{fold}'
      --scenes 'data/benchmark/{fold}/dataset' --out 'data/benchmark_eval/{fold}/{method}/crowd_{crowd}' --crowd '{crowd}'
    deps:
      - data/benchmark/${item.fold}/dataset
      - pipeline/evaluate.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control
      - socialnav/data/scene.py
      - socialnav/env/actions.py
      - socialnav/env/crowd.py
      - socialnav/env/kernels.py
      - socialnav/env/replay.py
      - socialnav/errors.py
      - socialnav/eval/evaluate.py
      - socialnav/eval/metrics.py
      - socialnav/eval/outcome.py
      - socialnav/eval/rollout.py
      - socialnav/eval/shared.py
      - socialnav/eval/stats.py
      - socialnav/eval/trace.py
      - socialnav/features
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/rl/acting.py
      - socialnav/rl/checkpoint.py
      - socialnav/rl/networks.py
      - socialnav/rl/params.py
      - socialnav/selection/checked.py
      - socialnav/stages.py
      - socialnav/viz/arrow.py
      - socialnav/viz/episode.py
      - socialnav/viz/layout.py
      - socialnav/viz/rrd.py
      - socialnav/viz/writer.py
    params:
      - env
      - features.r1
      - features.r2
      - features.tau
      - features.intimate
      - features.speed_eps
      - features.count_cap
      - features.sf_a
      - features.sf_b
      - features.sf_lambda
      - features.sf_threshold
      - features.terminal_features
      - baselines
      - eval.intimate
      - eval.personal
      - eval.bootstrap
      - eval.confidence
      - eval.max_peds
      - eval.crowd_reaction_distance
      - eval.crowd_rejoin_time
      - benchmark.folds.${item.fold}.test
    outs:
      - data/benchmark_eval/${item.fold}/${item.method}/crowd_${item.crowd}/episodes.parquet
    metrics:
      - data/benchmark_eval/${item.fold}/${item.method}/crowd_${item.crowd}/metrics.json

  bench_report:   # reports/benchmark.md: per-fold tables with the mean, paired tests against benchmark.reference
    cmd: socialnav benchmark-report --eval data/benchmark_eval --out reports
    deps:
      - data/benchmark_eval
      - pipeline/benchmark_report.py
      - socialnav/__init__.py
      - socialnav/artifacts
      - socialnav/config
      - socialnav/control/params.py
      - socialnav/data/scene.py
      - socialnav/errors.py
      - socialnav/eval/paired.py
      - socialnav/eval/stats.py
      - socialnav/floatpath.py
      - socialnav/il/params.py
      - socialnav/io
      - socialnav/irl/params.py
      - socialnav/methods.py
      - socialnav/report/__init__.py
      - socialnav/report/benchmark.py
      - socialnav/report/build.py
      - socialnav/report/claims.py
      - socialnav/report/figures.py
      - socialnav/report/markdown.py
      - socialnav/report/recordings.py
      - socialnav/report/results.py
      - socialnav/report/reward_probe.py
      - socialnav/report/seeds.py
      - socialnav/report/summary.py
      - socialnav/report/tables.py
      - socialnav/rl/params.py
      - socialnav/stages.py
    params:
      - benchmark
      - eval.bootstrap
      - eval.confidence
      - eval.crowd
      - eval.compare_crowds
    outs:
      - reports/benchmark.md
      - reports/benchmark_summary.md   # README's benchmark table (socialnav readme --benchmark)
      - reports/benchmark_outcomes.png   # success against collisions per method and fold, under both crowds
    metrics:
      - reports/benchmark.json

plots:
  - reports/plots/drift.csv:
      x: segment_frames
      y: drift_m
      template: linear
  - reports/plots/training.csv:
      x: iteration
      y: svf_diff
