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
  threads: 0
  max_episode_steps: 0
model:
  kind: plex
  hidden: 64
  obs:
    kind: image
    image:
      cameras: [corner]
      image_size: 84
      crop_size: 84
      trunk: light
      light_channels: 16
      keypoints: 16
      feature_dim: 64
      torchscript_path: ""
      torchscript_dim: 0
    lowdim_dim: 0
    lowdim_encoder: identity
    lowdim_hidden: []
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  condition_on_returns: false
  lookahead: 1
  planner:
    layers: 2
    heads: 2
    context: 10
    position: relative
    max_timestep: 2000
    resid_dropout: 0.20000000000000001
    attn_dropout: 0.20000000000000001
    embd_dropout: 0.10000000000000001
  executor:
    layers: 2
    heads: 2
    context: 10
    position: relative
    max_timestep: 2000
    resid_dropout: 0.20000000000000001
    attn_dropout: 0.20000000000000001
    embd_dropout: 0.10000000000000001
  pos_on_predicted: true
  action_head:
    kind: deterministic
    hidden_layers: 1
    modes: 5
    min_std: 0.0001
  mlp_hidden: [256, 256]
  rnn:
    layers: 2
    hidden: 1000
    horizon: 10
  tune:
    image_encoder: all
    embeddings: all
    planner: all
    executor: all
    reference_always_trainable: true
  seed: 0
sampler:
  context: 10
  lookahead: 1
  batch_size: 32
  goal_style: first-success
  goal_n: 10
  goal_source: same
  valid_fraction: 0
  seed: 0
  threads: 1
  prefetch: 4
  return_scale: 1
  reward_type: native
  return_discount: 1
  datasets: []
ex:
  stage: ex
  tune:
    image_encoder: all
    embeddings: all
    planner: none
    executor: all
    reference_always_trainable: true
  init: ""
  lr: 0.00050000000000000001
  weight_decay: 1.0000000000000001e-05
  warmup_steps: 100
  grad_clip: 0.25
  iterations: 8
  steps_per_iteration: 250
  valid_batches: 4
  log_every: 10
  save_iterations: true
  embedding_cache: auto
  cache_dir: ""
  threads: 1
  device: cpu
  seed: 0
pl:
  stage: pl
  tune:
    image_encoder: none
    embeddings: none
    planner: all
    executor: none
    reference_always_trainable: true
  init: ""
  lr: 0.00050000000000000001
  weight_decay: 1.0000000000000001e-05
  warmup_steps: 100
  grad_clip: 0.25
  iterations: 6
  steps_per_iteration: 500
  valid_batches: 4
  log_every: 10
  save_iterations: true
  embedding_cache: auto
  cache_dir: ""
  threads: 1
  device: cpu
  seed: 0
ft:
  stage: ft
  tune:
    image_encoder: none
    embeddings: none
    planner: last_block
    executor: none
    reference_always_trainable: true
  init: ""
  lr: 0.00050000000000000001
  weight_decay: 1.0000000000000001e-05
  warmup_steps: 20
  grad_clip: 0.25
  iterations: 4
  steps_per_iteration: 50
  valid_batches: 0
  log_every: 10
  save_iterations: true
  embedding_cache: auto
  cache_dir: ""
  threads: 1
  device: cpu
  seed: 0
bc:
  stage: bc
  tune:
    image_encoder: all
    embeddings: all
    planner: all
    executor: all
    reference_always_trainable: true
  init: ""
  lr: 0.00050000000000000001
  weight_decay: 1.0000000000000001e-05
  warmup_steps: 50
  grad_clip: 0.25
  iterations: 4
  steps_per_iteration: 100
  valid_batches: 0
  log_every: 10
  save_iterations: true
  embedding_cache: auto
  cache_dir: ""
  threads: 1
  device: cpu
  seed: 0
eval:
  task: ""
  episodes: 50
  seed: 1000
  max_steps: 0
  success_hold: 5
  num_envs: 10
  threads: 2
  mode: plex
  goal_source: demos
  goal_seed: 900000
  goal_demos_count: 10
  goal_demos: ""
  goal_demos_first: 0
  video_episodes: []
  video_dir: ""
  video_size: 168
  target_return_draw: fixed
  target_return: 0
  target_return_low: 0
  target_return_high: 0
  return_scale: 1
  reward_type: native
  return_discount: 1
eval_every: 2
handoff: latest
finetune_on_all_demos: true
ft_full_executor: last_block