# socialnav parameters. Every key is validated (socialnav/config/): a misspelt key
# or an out-of-range value fails with the key's name. Units in the comments; every value that
# sizes memory or time has a bound (the Field descriptions there). Names (scenes, datasets)
# become file names and parts of dvc.yaml commands: 1-64 letters, digits, '_', '.', '-'.

data:
  # The scene registry: name -> where its raw file comes from and how to read it. Names are free;
  # features.scenes, train.scenes and eval.datasets may only use registered names. Per scene:
  #   format: vsp (UCY splines, pixels) | social_gan ("frame ped x y", m) | obsmat (ETH "frame ped x z y vx vz vy", m)
  #   file: absolute path, path relative to the repository, or a file name in the data mirror
  #   url: pinned public URL (used when data.download and no local copy);  sha256: full digest (null: unpinned,
  #   accepted and its digest recorded in <scene>.json);  video_fps: rate of the frame indices (default 25);
  #   frame_step: text formats, video frames between rows (null: most common spacing);
  #   pixel_to_metre: vsp only, {x_scale, x_offset, y_scale, y_offset} (null: UCY's, homography/students03/H.txt)
  scenes:
    students001:
      format: vsp
      file: students001.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/students01/annotation.vsp
      sha256: 9336fb77b6962caf5fa10eaece13c302c6012033558e41f7e07e33213b8c7b0d
    students003:
      format: vsp
      file: students003.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/students03/annotation.vsp
      sha256: 4bdb5ce1bbeccc66c74aa35e2fbd0e1ecc0bdc650d7f5382e704cc07cbb47838
    crowds_zara01:
      format: vsp
      file: crowds_zara01.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/zara01/annotation.vsp
      sha256: 20ddd7a32b249315cdb9420dee07ed61ff2068f7032406dbf9fdf5725c2dc739
    crowds_zara02:
      format: vsp
      file: crowds_zara02.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/zara02/annotation.vsp
      sha256: e8498fa91f3d83785ff3a767800b868a6abde82a49711a6a35c516890f281861
    crowds_zara03:
      format: vsp
      file: crowds_zara03.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/zara03/annotation.vsp
      sha256: aa0b3dfa51f763f7ddd1645ffc8963a4ec40419b028f4f35b58863ccbfb932c3
    uni_examples:
      format: vsp
      file: uni_examples.vsp
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/uni_examples/annotation.vsp
      sha256: 77b1bce56a629482af5b4cca53f1ac1b13a4c6358509bd5a65bea155dbc57296
    seq_eth:                 # ETH (BIWI walking pedestrians): 2.5 Hz rows, frame indices of 15 fps video
      format: obsmat
      file: seq_eth_obsmat.txt
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/ETH/seq_eth/obsmat.txt
      sha256: d452ae2185ecb1164c2fdf31e75f6236f4c2ffc02c751a6b2ae921740cbc60d1
      video_fps: 15.0
    seq_hotel:               # ETH hotel: frame indices of 25 fps video; one single-row pedestrian (dropped, counted)
      format: obsmat
      file: seq_hotel_obsmat.txt
      url: https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/ETH/seq_hotel/obsmat.txt
      sha256: 2b8577595204a6b780b80258fd50da35adb7293e3e06ad6f8e1b60965e7dde6e
      video_fps: 25.0
  mirror: null               # local folder with the raw files ($SOCIALNAV_DATA_MIRROR wins)
  download: true             # fall back to the pinned public URLs (OpenTraj) if not found locally
  interpolation: linear      # linear | pchip (both never overshoot between control points / rows)
  min_control_points: 4      # vsp splines with fewer control points are dropped (paper's counts), 2 .. 1000
  min_track_rows: 2          # social_gan/obsmat pedestrians with fewer rows are dropped (counted in <scene>.json), 2 .. 1000
  max_gap_s: 120.0           # s: a track is split where consecutive samples are further apart (a reappearance; UCY max 110.8)
  max_speed: 5.0             # m/s: faster motion between consecutive samples is reported (warning, <scene>.json; UCY max 3.2)
  fps: 25.0                  # frames/s of the resampled scenes (the environment's dt = 1/fps s)

env:
  heading_deltas_deg: [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]  # heading change per action, degrees
  speed_deltas: [-0.225, -0.1125, 0.0, 0.1125, 0.225]                # speed change per action, m/s
  v_max: 1.8                 # maximum agent speed, m/s
  agent_radius: 0.12         # agent disc radius, m
  ped_radius: 0.12           # pedestrian disc radius, m
  goal_radius: 0.3           # goal reached within this distance, m
  horizon_factor: 1.5        # episode horizon H_p = ceil(factor * T_p), T_p the pedestrian's length (frames)
  init_motion: pedestrian    # pedestrian (its initial heading and speed) | rest (speed 0)
  terminate_on_collision: true  # end *training* episodes at a collision (evaluation never does)
  control_every: 10          # frames per decision of a learned policy, held in between (10 = 2.5 Hz; 1 = the paper's 25 Hz)
  decide_on: any_change      # also decide at once when the risk changes: interval (never) | new_high (a risk bin becomes high) | any_change (a bin changes level); training, SVFs, evaluation and the _k<N> baselines (docs/results.md: any_change won on 3 seeds)

features:
  sets: [risk, risk_ext, sam_gc, vasquez_f1_gc, vasquez_f3_gc, risk_ttc]  # feature sets to precompute
  scenes: [students003, students001, crowds_zara01, crowds_zara02, crowds_zara03, uni_examples, seq_eth, seq_hotel]  # scenes to precompute (train.scenes and the benchmark folds' training scenes)
  r1: 0.8                    # inner risk ring radius, m
  r2: 1.35                   # outer risk ring radius, m
  tau: 0.36                  # apparent-safety threshold for high risk, m
  intimate: 0.36             # risk_ext intimate-space radius, m
  speed_eps: 1.0e-6          # speeds below this count as zero, m/s
  count_cap: 5               # cap on pedestrian counts (sam_gc, vasquez_f3_gc), count
  sf_a: 2.0                  # vasquez_f3 repulsion strength A, dimensionless
  sf_b: 0.3                  # vasquez_f3 repulsion range B, m
  sf_lambda: 0.35            # vasquez_f3 anisotropy lambda, dimensionless
  sf_threshold: 0.5          # vasquez_f3: pedestrians with magnitude above this are counted
  terminal_features: last    # absorbing terminal state = last features + its bit (zero: all-zero canonical state; see docs/results.md)

irl:
  iterations: 100            # IRL iterations (one reward update each): many small steps, reward and policy interleaved (docs/results.md)
  rl_updates_per_iter: 6     # A2C updates per IRL iteration (100 x 6: the same A2C budget as 10 x 60)
  reward_lr: 0.005           # SGD learning rate of the reward net (paper 5e-4 over 72 h; see docs/results.md)
  reward_hidden: 256         # reward net hidden units
  reward_output: tanh        # tanh (bounded, docs/method.md §4) | linear (scale held by reward_l2)
  reward_optimizer: sgd      # sgd | adam
  reward_steps: 1            # reward-net gradient steps per IRL iteration (on the same two SVFs)
  reward_l2: 0.0             # L2 penalty on the reward net's weights, added to Eq. 3's loss

rl:
  solver: a2c                # policy solver of rl_risk and of MEDIRL's inner loop: a2c (ours) | sb3_ppo (the sb3 extra)
  ppo_epochs: 4              # sb3_ppo: optimisation epochs over each rollout
  ppo_minibatches: 4         # sb3_ppo: minibatches per epoch (size n_steps x slots / this)
  ppo_clip_range: 0.2        # sb3_ppo: clip range of the probability ratio
  lr: 1.0e-3                 # Adam learning rate of the policy (paper 1e-4 over 72 h)
  hidden: 256                # shared hidden units of the policy
  gamma: null                # discount per decision; null: from horizon_s (set one of the two)
  horizon_s: 8.0             # discount as a time horizon, s: gamma = 1 - decision interval / horizon_s = 0.95 at 2.5 Hz
  gae_lambda: 1.0            # GAE(lambda) advantages (1: n-step returns)
  n_steps: 16                # decisions per A2C update (n-step bootstrapped returns)
  entropy_coef: 0.01         # entropy bonus weight
  value_coef: 0.5            # value loss weight
  max_grad_norm: 0.5         # gradient-norm clip
  goal_reward: 1.0           # rl_risk baseline: reward at the goal
  collision_reward: -1.0     # rl_risk baseline: reward at a collision
  progress_reward: 1.0       # rl_risk baseline: reward per metre of decrease of distance to the goal (docs/method.md §4: 0.001, too weak)

bc:                          # behaviour cloning, bc_risk / bc_risk_ext (socialnav/il/bc.py): cross-entropy on the policy's action head
  epochs: 30                 # most epochs over the demonstrations (one checkpoint each; early stopping may end sooner)
  batch_size: 256            # decisions per minibatch
  lr: 1.0e-3                 # Adam learning rate
  holdout: 0.2               # fraction of the training pedestrians held out (drawn by the seed) for early stopping, [0, 1)
  patience: 5                # stop after this many epochs without a lower held-out loss

gail:                        # GAIL, gail_risk (socialnav/il/adversarial.py): state-only discriminator D(s), policy by rl.solver
  iterations: 10             # iterations: solver updates, then sampled agent rollouts, then discriminator steps
  rl_updates_per_iter: 60    # policy-solver updates per iteration (as irl.rl_updates_per_iter)
  disc_hidden: 256           # discriminator hidden units
  disc_lr: 0.01              # Adam learning rate of the discriminator
  disc_steps: 10             # discriminator gradient steps per iteration (full batch)
  disc_l2: 0.0               # L2 penalty on the discriminator's weights
  reward: positive           # policy reward of a reached state: positive = -log(1 - D) >= 0 | logit = log D - log(1 - D)
  agent_rollouts: 1          # sampled rollouts of every training pedestrian per iteration (the agent's samples)

airl:                        # AIRL, airl_risk (socialnav/il/adversarial.py): f = g(s) + gamma h(s') - h(s), g is the learned reward
  iterations: 10             # iterations: solver updates, then sampled agent rollouts, then discriminator steps
  rl_updates_per_iter: 60    # policy-solver updates per iteration (as irl.rl_updates_per_iter)
  reward_hidden: 256         # hidden units of g(s), the learned reward (recorded like MEDIRL's)
  shaping_hidden: 256        # hidden units of the shaping term h(s)
  reward_output: tanh        # output of g and h: tanh (bounded in (-1, 1) like irl's reward) | linear (unbounded, Fu et al.)
  disc_lr: 1.0e-3            # Adam learning rate of g and h
  disc_steps: 10             # discriminator gradient steps per iteration (full batch)
  disc_l2: 0.0               # L2 penalty on the weights of g and h
  entropy_weight: 0.1        # weight w of -log pi(a|s) in the policy's reward f - w log pi: 1 = log D - log(1 - D) (Fu et al.); 0 = f alone (docs/results.md)
  agent_rollouts: 1          # sampled rollouts of every training pedestrian per iteration (the agent's transitions)

train:
  scenes: [students003]      # training scenes, demonstrations pooled (the paper: students003 alone)
  methods: [irl_risk, irl_sam_gc, irl_vasquez_f1_gc, irl_vasquez_f3_gc, rl_risk, irl_risk_ext, irl_risk_ttc, irl_risk_ttc_nc, bc_risk, gail_risk, airl_risk]  # learned methods (bc_*, gail_*, airl_*: the imitation learners, socialnav/il)
  seeds: [0, 1, 2]           # seeds to train: learned-method intervals are across seeds and episodes (paper: 21)
  max_peds: null             # use only the first N training pedestrians (null: all)
  device: cpu                # cpu | cuda
  num_threads: 1             # torch threads per process (1 keeps parallel workers from oversubscribing)
  demonstrations: all        # all | no_contact (without the pedestrians whose own motion touches another disc); irl_risk_ttc_nc keeps its own: no_contact
  pool_sample: null          # null: every training pedestrian each iteration | N: N solver slots cycling over the pool (order drawn by the seed), each iteration's SVF over N pedestrians drawn afresh (a pool of <= N trains as null)
  select_by: svf_diff        # checkpoint kept per seed of irl_*, rl_risk: svf_diff (smallest, paper Sec. V-B) | goal_rate (highest training goal rate); bc_*: lowest held-out loss, gail_*/airl_*, irl_risk_ttc_nc: goal_rate (their own rules)

baselines:
  potential_field:
    k_att: 1.0               # goal attraction gain
    k_rep: 0.5               # pedestrian repulsion gain
    influence: 1.35          # repulsion range, m
    slow_distance: 0.8       # slow down when a pedestrian is closer than this, m
    preferred_speed: 1.2     # walking speed wanted, m/s
  social_force:
    tau: 0.5                 # relaxation time, s
    a: 2.1                   # repulsion strength, m/s^2
    b: 0.3                   # repulsion range, m
    lambda: 0.35             # anisotropy, dimensionless
    preferred_speed: 1.2     # desired speed, m/s
  orca:
    neighbor_dist: 3.0       # m
    max_neighbors: 10        # count
    time_horizon: 2.0        # s
    preferred_speed: 1.2     # m/s

eval:
  datasets:                  # evaluation dataset -> scenes pooled in it
    students001: [students001]
    zara: [crowds_zara01, crowds_zara02, crowds_zara03]
    students003: [students003]
  baselines: [potential_field, social_force, orca, straight_to_goal, keep_course, ground_truth,  # deciding every frame
              potential_field_k10, social_force_k10, orca_k10, straight_to_goal_k10]  # deciding every 10 frames, as the learned policies (<controller>_k<N>)
  drift_segments: [10, 25, 50, 100, 200]  # drift segment lengths S_T, frames
  intimate: 0.45             # intimate-space radius, m
  personal: 1.2              # personal-space radius, m
  bootstrap: 1000            # bootstrap resamples over episodes
  confidence: 0.95           # confidence level of every interval
  max_peds: null             # evaluate only the first N pedestrians per scene (null: all)
  crowd: replay              # replay (the data, the paper's protocol) | reactive (pedestrians step round the agent)
  crowd_reaction_distance: 2.0  # reactive: a pedestrian farther than this from the agent follows its recording, m
  crowd_rejoin_time: 1.0     # reactive: time constant of the return to the recorded path, s
  compare_crowds: [reactive]  # crowds every method is also evaluated against (outcomes only); [] for none

record:
  episodes: all              # all (every episode of every method, dataset and seed) | sample (first per_dataset episodes + up to per_dataset collisions, best seed) | none
  per_dataset: 20            # episodes recorded per method and dataset with `sample`
  methods: null              # record only these methods (null: every evaluated one)
  seeds: null                # with all: record only these seeds of the learned methods (null: every seed)

report:
  confidence: 0.95           # confidence level of report intervals
  recordings_per_kind: 3     # recordings linked per kind (worst collisions, longest drift, successes)

benchmark:                   # the ETH/UCY leave-one-out benchmark (make benchmark; docs/benchmark.md): a fold's runs are the main ones with its scenes
  folds:                     # fold -> test scenes (one pooled evaluation dataset) and training scenes (demonstrations pooled); Social GAN's split
    eth:   {test: [seq_eth], train: [seq_hotel, students001, students003, crowds_zara01, crowds_zara02, uni_examples, crowds_zara03]}  # fold ETH (seq_eth)
    hotel: {test: [seq_hotel], train: [seq_eth, students001, students003, crowds_zara01, crowds_zara02, uni_examples, crowds_zara03]}  # fold HOTEL
    univ:  {test: [students001, students003], train: [seq_eth, seq_hotel, crowds_zara01, crowds_zara02, uni_examples, crowds_zara03]}  # fold UNIV (students001 + students003)
    zara1: {test: [crowds_zara01], train: [seq_eth, seq_hotel, students001, students003, crowds_zara02, uni_examples, crowds_zara03]}  # fold ZARA1
    zara2: {test: [crowds_zara02], train: [seq_eth, seq_hotel, students001, students003, crowds_zara01, uni_examples, crowds_zara03]}  # fold ZARA2
  methods: [irl_risk, irl_sam_gc, rl_risk, bc_risk, gail_risk, irl_risk_ttc_nc]  # learned methods of every fold
  baselines: [potential_field, social_force, orca, straight_to_goal, keep_course, ground_truth,  # baselines of every fold
              potential_field_k10, social_force_k10, orca_k10, straight_to_goal_k10]
  seeds: [0, 1, 2, 3, 4]     # seeds per fold and learned method: 5, so that the seed-level intervals hold (docs/benchmark.md#intervals)
  pool_sample: 430           # train.pool_sample of the folds' runs: an iteration costs what N pedestrians do, whatever the pool (430: students003's; docs/benchmark.md#cost)
  budget: {}                 # trainer section -> its budget in the folds' runs (irl: irl.iterations, for irl_* and rl_risk; gail, airl: iterations; bc: epochs); {}: the main run's (a smaller one is a quick run, not the numbers: docs/benchmark.md#cost)
  updates_per_iter: {}       # trainer section -> its rl_updates_per_iter in the folds' runs (irl: for irl_* and rl_risk; gail; airl); {}: the main run's (profiles/benchmark_hour.yaml: fewer iterations of more updates, docs/benchmark.md#the-benchmark-in-an-hour)
  reference: irl_risk        # compared with every other method episode by episode (McNemar, Wilcoxon, Holm-corrected, the seed as the unit); irl_risk_ttc_nc is the second reference when it runs

runner:                      # how `socialnav repro` (make repro) runs the stale stages of dvc.yaml; no stage reads it
  executor: local            # local (worker processes on this machine) | ray (one task per stage on a Ray cluster)
  workers: null              # local worker processes (null: every core)
  ray_address: null          # Ray cluster address for executor ray (null: $RAY_ADDRESS)
