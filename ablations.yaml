# `socialnav ablate --variants ablations.yaml`: the levers of README "Ablations" (issue 9).
# Each variant is params.yaml plus these overrides; every run: irl_risk and rl_risk, seeds 0-2,
# trained on students003, evaluated on students001 and zara (goal rate, collisions, deg/step).
paper_25hz:            # the paper's literal setting: a decision every frame (25 Hz), gamma 0.95 per step
  - env.control_every=1
k10:                   # a decision every 10 frames (2.5 Hz), gamma 0.95 per decision (8 s horizon)
  - env.control_every=10
k10_gamma098:          # longer credit horizon: 20 s
  - env.control_every=10
  - rl.gamma=0.98
k10_gae095:            # GAE(0.95) advantages
  - env.control_every=10
  - rl.gae_lambda=0.95
k10_reward_adam:       # reward net: Adam (lr 1e-3), 5 steps per iteration, L2 1e-4
  - env.control_every=10
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.reward_l2=0.0001
k10_budget20:          # twice the IRL iterations
  - env.control_every=10
  - irl.iterations=20
k10_linear_adam:       # unbounded (linear) reward output, Adam 1e-3 x 5 steps per iteration, L2 1e-3
  - env.control_every=10
  - irl.reward_output=linear
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.reward_l2=0.001
paper_25hz_linear_adam:
  - env.control_every=1
  - irl.reward_output=linear
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.reward_l2=0.001
k5_linear_adam:        # a decision every 5 frames (5 Hz)
  - env.control_every=5
  - irl.reward_output=linear
  - irl.reward_optimizer=adam
  - irl.reward_lr=0.001
  - irl.reward_steps=5
  - irl.reward_l2=0.001
k5:
  - env.control_every=5
