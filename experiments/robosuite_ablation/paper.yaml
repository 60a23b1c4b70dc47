# The paper's Robosuite ablation (section 4.2, Figure 3; Tables 5-6): 9 Panda tasks, |TTD| 5 to
# 75, 10 seeds; PLEX with ResNet-18 encoders on two 84x84 cameras, hidden 256, 3 + 3 layers x
# 4 heads, K 30; the DT with 4 layers and otherwise the same; BC from scratch 10 x 500 steps,
# batch 256, LR 5e-4, weight decay 1e-5; 50 evaluation episodes of at most 700 steps after
# every iteration, the best iteration reported. Needs a GPU.
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
tasks: [Lift, Stack, Door, NutAssemblyRound, NutAssemblySquare, PickPlaceBread, PickPlaceCan, PickPlaceMilk,
        PickPlaceCereal]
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
  hidden: 256
  obs:
    kind: image
    image: {image_size: 84, crop_size: 76, trunk: resnet18, keypoints: 32, feature_dim: 64}
  proprio_dim: 9
  action_dim: 7
  masked: [action]
  lookahead: 1
  planner: {layers: 3, heads: 4, context: 30}
  executor: {layers: 3, heads: 4, context: 30}
dt_model:
  kind: dt
  hidden: 256
  obs:
    kind: image
    image: {image_size: 84, crop_size: 76, trunk: resnet18, keypoints: 32, feature_dim: 64}
  proprio_dim: 9
  action_dim: 7
  masked: [action]
  planner: {layers: 4, heads: 4, context: 30, max_timestep: 2000}
  action_head: {kind: deterministic, hidden_layers: 0}
sampler: {context: 30, batch_size: 256, goal_style: first-success, goal_source: other, threads: 4, prefetch: 8,
          return_scale: 100}
train: {iterations: 10, steps_per_iteration: 500, warmup_steps: 200, valid_batches: 0, device: cuda}
eval: {episodes: 50, num_envs: 25, threads: 8, max_steps: 700, goal_source: demos, goal_demos_count: 10}
eval_every: 1
