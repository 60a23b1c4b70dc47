# Ablation: the paper's Meta-World instance (metaworld_paper.yaml) with absolute learned
# window-position encodings instead of relative ones; everything else identical.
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
  planner: {layers: 3, heads: 4, context: 30, position: absolute,
            resid_dropout: 0.2, attn_dropout: 0.2, embd_dropout: 0.1}
  executor: {layers: 3, heads: 4, context: 30, position: absolute,
             resid_dropout: 0.2, attn_dropout: 0.2, embd_dropout: 0.1}
  action_head: {kind: deterministic, hidden_layers: 1}
  tune: {image_encoder: all, embeddings: all, planner: all, executor: all}
  seed: 0
