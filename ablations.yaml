# `socialnav ablate --variants ablations.yaml`: the levers of docs/results.md "Ablations" (issue 9).
# Each variant is params.yaml plus these overrides; every variant measured before today's defaults pins the
# values it ran with (env.decide_on, irl.iterations, irl.rl_updates_per_iter, irl.reward_lr). Its table: irl_risk
# (and rl_risk where the lever can matter to it) x seeds 0-2, trained on students003, evaluated on students001
# and zara.
# `terminal_features=zero` is the encoding before issue 9 (every terminal state all-zero + one bit).
# `rl.gamma=0.95` pins the discount per decision these runs used (the default is now rl.horizon_s: 8 s).
paper_25hz:            # the paper's literal setting: a decision every frame (25 Hz), gamma 0.95 per step
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=1
  - features.terminal_features=zero
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10:                   # a decision every 10 frames (2.5 Hz), gamma 0.95 per decision (8 s horizon)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=zero
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10_gamma098:          # longer credit horizon: 20 s
  - env.decide_on=interval
  - env.control_every=10
  - features.terminal_features=zero
  - rl.gamma=0.98
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10_linear_adam:       # unbounded (linear) reward output, Adam 1e-3 x 5 steps per iteration, L2 1e-3
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=zero
  - irl.reward_output=linear
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.reward_l2=0.001
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
paper_25hz_last:       # terminal states keep the features where the episode ended
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=1
  - features.terminal_features=last
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10_last:
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k5_last:               # a decision every 5 frames (5 Hz)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=5
  - features.terminal_features=last
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k5_last_adam:          # reward net: Adam 1e-3 x 5 steps per iteration
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=5
  - features.terminal_features=last
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
k10_last_adam:
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
k5:                    # rl_risk at 5 Hz (the terminal encoding does not reach its handcrafted reward)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=5
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10_last_20x30:        # the same A2C budget in 20 IRL iterations of 30 updates (twice the reward updates)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - irl.iterations=20
  - irl.rl_updates_per_iter=30
  - irl.reward_lr=0.05
k10_last_20x30_lr002:  # ... with a smaller reward step (SGD 0.02)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - irl.iterations=20
  - irl.rl_updates_per_iter=30
  - irl.reward_lr=0.02
k10_last_20x60:        # budget: twice the default's IRL iterations (the default is k10_last)
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - irl.iterations=20
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
k10_last_lr3e-4:       # slower, steadier policy: Adam 3e-4
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - rl.lr=0.0003
k10_last_ent003:       # more exploration: entropy bonus 0.03
  - env.decide_on=interval
  - rl.gamma=0.95
  - env.control_every=10
  - features.terminal_features=last
  - rl.entropy_coef=0.03
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05

# Issue 21 ("a MEDIRL that learns to avoid, and is stable"): one lever at a time against the defaults
# of that time (a decision every 10 frames and no events, env.decide_on: interval, which each variant pins;
# terminal_features last, 10 IRL iterations x 60 A2C updates). decide_any_change won and is today's default.
# Runs are shared by training params, so defaults / select_goal_rate / budget_3x / budget_10x are one run per
# seed, extended.
defaults:              # the defaults of that time
  - env.decide_on=interval
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
select_goal_rate:      # the checkpoint with the highest training goal rate, not the smallest SVF difference
  - env.decide_on=interval
  - train.select_by=goal_rate
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
decide_new_high:       # also decide at once when a risk bin becomes high
  - env.decide_on=new_high
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
decide_any_change:     # also decide at once when any risk bin changes level
  - env.decide_on=any_change
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
steps_100x6:           # the same A2C budget in 100 IRL iterations of 6 updates (10x the reward updates)
  - env.decide_on=interval
  - irl.iterations=100
  - irl.rl_updates_per_iter=6
  - irl.reward_lr=0.05
steps_100x6_lr005:     # ... with a 10x smaller reward step (the same total reward movement)
  - env.decide_on=interval
  - irl.iterations=100
  - irl.rl_updates_per_iter=6
  - irl.reward_lr=0.005
solver_ppo:            # SB3 PPO as MEDIRL's inner solver
  - env.decide_on=interval
  - rl.solver=sb3_ppo
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
budget_3x:             # 3x the training budget (30 IRL iterations x 60 updates)
  - env.decide_on=interval
  - irl.iterations=30
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
budget_10x:            # 10x (100 x 60)
  - env.decide_on=interval
  - irl.iterations=100
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
tau_018:               # half the apparent-safety threshold of "high" risk: 15.6% of the expert states high, not 25.7%
  - env.decide_on=interval
  - features.tau=0.18
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
tau_012:               # a third of it: 10.3% high, near the authors' own expert files (11.7%)
  - env.decide_on=interval
  - features.tau=0.12
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
il:                    # the defaults: the imitation learners (issue 24) next to irl_risk, same features, budget, schedule
  - env.decide_on=interval
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
airl_fu:               # AIRL's policy reward exactly log D - log(1 - D) (entropy weight 1) with unbounded g, h (Fu et al.)
  - env.decide_on=interval
  - airl.reward_output=linear
  - airl.entropy_weight=1.0
  - airl.disc_lr=0.01
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
gail_logit:            # GAIL's policy reward log D - log(1 - D) instead of -log(1 - D)
  - env.decide_on=interval
  - gail.reward=logit
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
il_goal_rate:          # irl_risk kept by the training goal rate, the rule gail_risk and airl_risk use (the same runs as il)
  - env.decide_on=interval
  - train.select_by=goal_rate
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05

# With the event rule (env.decide_on: any_change), the levers that helped one at a time above, on the defaults
# of that time (10 x 60, reward lr 0.05, which they pin). events_defaults and events_select_goal_rate share their
# runs; events_steps_100x6_lr005 won on 3 seeds and is today's default (irl.iterations 100 x 6, reward lr 0.005).
events_defaults:
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
events_select_goal_rate:
  - train.select_by=goal_rate
  - irl.iterations=10
  - irl.rl_updates_per_iter=60
  - irl.reward_lr=0.05
events_steps_100x6_lr005:
  - irl.iterations=100
  - irl.rl_updates_per_iter=6
  - irl.reward_lr=0.005

# Issue 31, on today's defaults (100 x 6, reward lr 0.005, any_change): the demonstrations without the ground
# truth's own contacts, and the checkpoint kept by the training goal rate (which the known answer for avoidance
# needs). `defaults_100x6` (params.yaml as it is) and `select_goal_rate_100x6` share their runs, as do the two
# no_contact variants.
defaults_100x6: []
select_goal_rate_100x6:
  - train.select_by=goal_rate
no_contact:
  - train.demonstrations=no_contact
no_contact_goal_rate:
  - train.demonstrations=no_contact
  - train.select_by=goal_rate
