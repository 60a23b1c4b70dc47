# The paper's last-layer finetuning of the Meta-World instance: only the planner's last
# GPT-2 block and its final LayerNorm train (about 5% of the parameters).
model:
  kind: plex
  hidden: 256
  obs:
    kind: image
    image: {cameras: [corner], image_size: 84, crop_size: 76, trunk: resnet18, keypoints: 32, feature_dim: 64}
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  lookahead: 1
  planner: {layers: 3, heads: 4, context: 30, position: relative}
  executor: {layers: 3, heads: 4, context: 30, position: relative}
  action_head: {kind: deterministic, hidden_layers: 1}
  tune: {image_encoder: none, embeddings: none, planner: last_block, executor: none}
