# A small end-to-end run of the positional-encoding ablation on the Panda suite (minutes on
# 2 cores): Lift only, |TTD| 5 and 10, the four variants, one seed, the CPU model with a very
# short schedule and short evaluation episodes. Shows the pipeline working, not the claim.
seeds: [0]
tasks: [Lift]
ttd_sizes: [5, 10]
variants: [plex_rel, plex_abs, dt_global, dt_global_returns]
data:
  suite: panda
  demos: 15                      # 10 training + 5 goal demos
  cameras: [agentview, robot0_eye_in_hand]
  proprio_keys: [robot0_eef_pos, robot0_eef_quat, robot0_gripper_qpos]
  image_size: 84
  seed: 0
plex_model:
  kind: plex
  hidden: 64
  obs:
    kind: image
    image: {image_size: 84, crop_size: 76, trunk: light, light_channels: 16, keypoints: 16, feature_dim: 64}
  proprio_dim: 9
  action_dim: 7
  masked: [action]
  lookahead: 1
  planner: {layers: 2, heads: 2, context: 10}
  executor: {layers: 2, heads: 2, context: 10}
  action_head: {kind: deterministic, hidden_layers: 1}
dt_model:
  kind: dt
  hidden: 64
  obs:
    kind: image
    image: {image_size: 84, crop_size: 76, trunk: light, light_channels: 16, keypoints: 16, feature_dim: 64}
  proprio_dim: 9
  action_dim: 7
  masked: [action]
  planner: {layers: 2, heads: 2, context: 10, max_timestep: 2000}
  action_head: {kind: deterministic, hidden_layers: 0}
sampler: {context: 10, batch_size: 16, goal_style: first-success, goal_source: other, threads: 1, return_scale: 100}
train: {iterations: 2, steps_per_iteration: 40, warmup_steps: 20, valid_batches: 0, threads: 1}
eval: {episodes: 5, num_envs: 5, threads: 2, max_steps: 200, goal_source: demos, goal_demos_count: 5}
eval_every: 1
