# Stage PL: the planner learns to predict the next observation's embedding from video-only
# demos, conditioned on a goal image. It starts from EX; the encoders stay frozen, so their
# embeddings are computed once (the embedding cache). See experiments/train/README.md.
model:
  kind: plex
  hidden: 64
  obs:
    kind: image
    image: {cameras: [corner], image_size: 84, crop_size: 76, trunk: light, light_channels: 32,
            keypoints: 32, feature_dim: 64}
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  lookahead: 1
  planner: {layers: 2, heads: 2, context: 10, position: relative}
  executor: {layers: 2, heads: 2, context: 10, position: relative}
  action_head: {kind: deterministic, hidden_layers: 1}
data:
  context: 10
  lookahead: 1
  batch_size: 32
  goal_style: first-success
  valid_fraction: 0.1
  threads: 1
  datasets:
    - {path: data/video, modality: video}
train:
  stage: pl
  init: runs/ex/checkpoints/best
  lr: 5.0e-4
  warmup_steps: 100
  iterations: 10
  steps_per_iteration: 100
  valid_batches: 4
