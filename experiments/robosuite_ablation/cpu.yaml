# The ablation sized for a 2-core CPU machine: three of the paper's tasks (an easy, a medium
# and a hard one, Figure 3's), the paper's five |TTD| sizes, the four variants, two seeds (120
# runs); the CPU model of the Meta-World cpu.yaml (light 16-channel trunk, hidden 64, 2 x 2
# heads, K 10), 4 x 150 BC steps at batch 32, 10 evaluation episodes of at most 400 steps after
# every iteration (the paper: 700). A probe on Lift (20 demos) reached 40% after 500 steps and
# fell to 0% by 1000, so the best-iteration protocol matters. Measured on the Panda suite:
# about 2.5 minutes per run, 5 hours in all; runs go seed-major, so seed 0 of every task and
# size finishes first, and an interrupted run resumes where it stopped.
seeds: [0, 1]
tasks: [Lift, PickPlaceCan, NutAssemblySquare]
ttd_sizes: [5, 10, 25, 50, 75]
variants: [plex_rel, plex_abs, dt_global, dt_global_returns]
data:
  suite: panda
  demos: 85                      # 75 training + 10 goal demos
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
sampler: {context: 10, batch_size: 32, goal_style: first-success, goal_source: other, threads: 1, prefetch: 4,
          return_scale: 100}
train: {iterations: 4, steps_per_iteration: 150, warmup_steps: 50, valid_batches: 0, threads: 1}
eval: {episodes: 10, num_envs: 10, threads: 2, max_steps: 400, goal_source: demos, goal_demos_count: 10}
eval_every: 1
