# Decision Transformer baseline as in the paper's Robosuite ablation: global timestep
# encoding (up to 2000), 4 layers, two 84x84 cameras, action tokens masked, returns off
# (set condition_on_returns: true for the return-conditioned variant).
model:
  kind: dt
  hidden: 256
  obs:
    kind: image
    image: {cameras: [agentview, robot0_eye_in_hand], image_size: 84, crop_size: 76, trunk: resnet18}
  proprio_dim: 9
  action_dim: 7
  masked: [action]
  condition_on_returns: false
  planner: {layers: 4, heads: 4, context: 30, position: global, max_timestep: 2000}
  action_head: {kind: deterministic, hidden_layers: 0}
