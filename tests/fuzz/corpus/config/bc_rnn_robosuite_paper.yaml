# Robomimic's image BC-RNN baseline (Mandlekar et al. 2021), the Robosuite reference point
# for PLEX: per camera ResNet-18 + spatial softmax (32 keypoints) + Linear 64, camera
# features concatenated with the 9 low-dim values (robot0_eef_pos 3, robot0_eef_quat 4,
# robot0_gripper_qpos 2, Robomimic's sorted key order), a 2 x 1000 LSTM over windows of 10
# steps from a zero state, and a 5-mode GMM head (tanh means, softplus + 1e-4 scales) with
# no hidden layers. Robomimic trains it with batch 16, Adam lr 1e-4 (data.context: 10,
# data.lookahead: 0, stage: bc). Deployment slides a 10-step window (see plex/models/bc_rnn.h).
model:
  kind: bc_rnn
  obs:
    kind: image
    image: {cameras: [agentview, robot0_eye_in_hand], image_size: 84, crop_size: 76, trunk: resnet18,
            keypoints: 32, feature_dim: 64}
  proprio_dim: 9
  action_dim: 7
  masked: [action]              # actions are targets only; proprio is an input
  planner: {context: 10}        # the window length every non-PLEX model uses = rnn.horizon
  rnn: {layers: 2, hidden: 1000, horizon: 10}
  action_head: {kind: gmm, modes: 5, min_std: 1.0e-4, hidden_layers: 0}
