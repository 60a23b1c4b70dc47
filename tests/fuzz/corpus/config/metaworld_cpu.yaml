# CPU-sized PLEX for 2-core machines: the light conv trunk instead of ResNet-18, hidden 64,
# 2 layers x 2 heads, K = 10. Same token layout and losses as the paper instance.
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
