# The README's main command: a small end-to-end PLEX run (under 10 minutes on 2 cores after
# the build): 6 video tasks, 2 target tasks, 2 seeds, the CPU model with short schedules, 30
# evaluation episodes per cell so the table's intervals mean something. The CPU choices of
# cpu.yaml's study (docs/experiments.md): play noise std 0.5 (the paper's text; the
# reference code uses 1.0) and no random crop (crop_size = image_size), under which the
# executor learns inverse dynamics within this budget. PL runs 3000 steps (cheap with the
# embedding cache): at 1000 its held-out future loss was still falling fast on both dev seeds.
seeds: [0, 1]
conditions: [ex_zero_shot, plex_zero_shot, plex_ft_video]
data:
  video_tasks: reach,push,pick-place,door-open,drawer-close,button-press
  target_tasks: door-lock,door-unlock
  video_episodes: 10
  play_episodes: 40
  play_noise_std: 0.5
  target_episodes: 10
  play_valid_episodes: 5
  video_valid_episodes: 2
  image_size: 84
  cameras: [corner]
model:
  kind: plex
  hidden: 64
  obs:
    kind: image
    image: {cameras: [corner], image_size: 84, crop_size: 84, trunk: light, light_channels: 16,
            keypoints: 16, feature_dim: 64}
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  planner: {layers: 2, heads: 2, context: 10, position: relative}
  executor: {layers: 2, heads: 2, context: 10, position: relative}
sampler: {context: 10, lookahead: 1, batch_size: 32, threads: 1}
ex: {iterations: 5, steps_per_iteration: 200, warmup_steps: 100, valid_batches: 4, threads: 1}
pl: {iterations: 5, steps_per_iteration: 600, warmup_steps: 100, valid_batches: 4, threads: 1}
ft: {iterations: 4, steps_per_iteration: 60, warmup_steps: 20, valid_batches: 0, threads: 1}
eval: {episodes: 30, num_envs: 10, threads: 2, goal_source: demos, video_episodes: [0]}
eval_every: 2
