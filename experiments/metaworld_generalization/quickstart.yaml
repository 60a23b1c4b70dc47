# The README's main command: a small end-to-end PLEX run (about 5-10 minutes on 2 cores):
# 6 video tasks, 2 target tasks, one seed, the CPU model with short schedules.
seeds: [0]
conditions: [ex_zero_shot, plex_zero_shot, plex_ft_video]
data:
  video_tasks: reach,push,pick-place,door-open,drawer-close,button-press
  target_tasks: door-lock,door-unlock
  video_episodes: 10
  play_episodes: 40
  target_episodes: 10
  image_size: 84
  cameras: [corner]
model:
  kind: plex
  hidden: 64
  obs:
    kind: image
    image: {cameras: [corner], image_size: 84, crop_size: 76, trunk: light, light_channels: 16,
            keypoints: 16, feature_dim: 64}
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  planner: {layers: 2, heads: 2, context: 10, position: relative}
  executor: {layers: 2, heads: 2, context: 10, position: relative}
sampler: {context: 10, lookahead: 1, batch_size: 32, threads: 1}
ex: {iterations: 5, steps_per_iteration: 200, warmup_steps: 100, valid_batches: 1, threads: 1}
pl: {iterations: 5, steps_per_iteration: 200, warmup_steps: 100, valid_batches: 1, threads: 1}
ft: {iterations: 4, steps_per_iteration: 60, warmup_steps: 20, valid_batches: 0, threads: 1}
eval: {episodes: 10, num_envs: 10, threads: 2, goal_source: demos, video_episodes: [0]}
