# The paper's Meta-World PLEX instance (Thomas et al. 2023, Tables 3-4; reference facts in
# docs/reference-deviations.md): one 84x84 `corner` camera, ResNet-18 + spatial softmax,
# hidden 256, planner and executor 3 layers x 4 heads, K = 30, lookahead 1, relative
# position encoding, proprio and action tokens masked, BC mode (no returns).
model:
  kind: plex
  hidden: 256
  obs:
    kind: image
    image:
      cameras: [corner]
      image_size: 84
      crop_size: 76
      trunk: resnet18
      keypoints: 32
      feature_dim: 64
  proprio_dim: 8
  action_dim: 4
  masked: [proprio, action]
  condition_on_returns: false
  lookahead: 1
  planner: {layers: 3, heads: 4, context: 30, position: relative,
            resid_dropout: 0.2, attn_dropout: 0.2, embd_dropout: 0.1}
  executor: {layers: 3, heads: 4, context: 30, position: relative,
             resid_dropout: 0.2, attn_dropout: 0.2, embd_dropout: 0.1}
  action_head: {kind: deterministic, hidden_layers: 1}
  tune: {image_encoder: all, embeddings: all, planner: all, executor: all}
  seed: 0
