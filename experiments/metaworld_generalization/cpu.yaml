# The generalisation experiment sized for a 2-core CPU machine: all 45 video tasks and the 5
# target tasks as in the paper, fewer episodes and steps, a CPU model (light conv trunk with
# 16 channels and keypoints, hidden 64, 2 x 2 heads, K 10).
#
# CPU choices from the study in docs/experiments.md (development seeds 0-2; the report seeds
# below were fixed before any final run):
#   play_noise_std 0.5   the paper's text (section 4.1); the reference code draws std 1.0,
#                        under which this model's executor learns nothing (held-out R^2 0.02)
#   crop_size 84         no random crop: per-frame crops of +-4 px swamp the ~1 px hand
#                        motion the executor must read (R^2 0.11 with crops, 0.29 without,
#                        after 1000 EX steps)
# Report seeds: 100-104 (C1-C3 are judged on these); tune with --set 'seeds=[0,1,2]'.
seeds: [100, 101, 102, 103, 104]
conditions: [ex_zero_shot, plex_zero_shot, plex_ft_video, plex_ft_full]
data:
  video_tasks: ml45-train
  target_tasks: ml45-test
  video_episodes: 10
  play_episodes: 40
  play_noise_std: 0.5
  target_episodes: 10
  play_valid_episodes: 5
  video_valid_episodes: 2
  image_size: 84
  cameras: [corner]
  seed: 0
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
  lookahead: 1
  planner: {layers: 2, heads: 2, context: 10, position: relative}
  executor: {layers: 2, heads: 2, context: 10, position: relative}
  action_head: {kind: deterministic, hidden_layers: 1}
sampler:
  context: 10
  lookahead: 1
  batch_size: 32
  goal_style: first-success
  threads: 1
  prefetch: 4
ex: {iterations: 8, steps_per_iteration: 250, warmup_steps: 100, valid_batches: 4, threads: 1}
pl: {iterations: 6, steps_per_iteration: 500, warmup_steps: 100, valid_batches: 4, threads: 1}
ft: {iterations: 4, steps_per_iteration: 50, warmup_steps: 20, valid_batches: 0, threads: 1}
bc: {iterations: 4, steps_per_iteration: 100, warmup_steps: 50, valid_batches: 0, threads: 1}
eval: {episodes: 50, num_envs: 10, threads: 2, goal_source: demos}
eval_every: 2
