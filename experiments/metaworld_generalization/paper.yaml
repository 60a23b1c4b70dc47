# The paper's sizes and schedules (section 4.1, Tables 3-4): ResNet-18 encoder, hidden 256,
# 3 layers x 4 heads, K 30; 100 video demos per ML45 train task, 75 noisy play trajectories
# per target task, 10 target demos; pretraining 10 x 250 steps, finetuning 10 x 100, batch
# 256, LR 5e-4, warmup 200; 50 evaluation episodes per iteration; 10 seeds. Needs a GPU.
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
data:
  video_episodes: 100
  play_episodes: 75
  target_episodes: 10
model:
  kind: plex
  hidden: 256
  obs:
    kind: image
    image: {cameras: [corner], image_size: 84, crop_size: 76, trunk: resnet18, keypoints: 32, feature_dim: 64}
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  planner: {layers: 3, heads: 4, context: 30, position: relative}
  executor: {layers: 3, heads: 4, context: 30, position: relative}
sampler: {context: 30, lookahead: 1, batch_size: 256, threads: 4, prefetch: 8}
ex: {iterations: 10, steps_per_iteration: 250, warmup_steps: 200, device: cuda}
pl: {iterations: 10, steps_per_iteration: 250, warmup_steps: 200, device: cuda}
ft: {iterations: 10, steps_per_iteration: 100, warmup_steps: 200, device: cuda}
bc: {iterations: 10, steps_per_iteration: 100, warmup_steps: 200, device: cuda}
eval: {episodes: 50, num_envs: 25, threads: 8, goal_source: demos}
