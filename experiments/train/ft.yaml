# Stage FT: the planner's last block (and final LayerNorm) on a few target-task demos, from PL.
# Video-only demos suffice (the paper's finetuning); with full demos the predicted action path
# trains too. See experiments/train/README.md.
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
  batch_size: 16
  goal_style: first-success
  valid_fraction: 0.2
  threads: 1
  datasets:
    - {path: data/target, modality: video}
train:
  stage: ft
  init: runs/pl/checkpoints/best
  lr: 5.0e-4
  warmup_steps: 50
  iterations: 5
  steps_per_iteration: 100
  valid_batches: 2
