// Tiny model pieces shared by the tests (the suite stays fast on 2 cores).
#pragma once

#include <string>
#include <vector>

#include "plex/models/config.h"

namespace plex::testing {

// 16x16 images cropped to 12, the light trunk with 4 channels, 4 keypoints, 8 features.
inline void UseTinyImages(models::ObsEncoderConfig* obs, std::vector<std::string> cameras) {
  obs->kind = "image";
  obs->image.cameras = std::move(cameras);
  obs->image.image_size = 16;
  obs->image.crop_size = 12;
  obs->image.trunk = "light";
  obs->image.light_channels = 4;
  obs->image.keypoints = 4;
  obs->image.feature_dim = 8;
}

// A tiny experiment model: hidden 16, tiny images of one camera, 1-layer 2-head transformers
// over K = 4 steps (planner and executor, or the DT's one).
inline void UseTinyExperimentModel(models::ModelConfig* m, const std::string& camera) {
  m->hidden = 16;
  UseTinyImages(&m->obs, {camera});
  for (auto* t : {&m->planner, &m->executor}) {
    t->layers = 1;
    t->heads = 2;
    t->context = 4;
  }
}

// bc_rnn: 2 LSTM layers of width 8 over the window the config already has (the horizon
// must equal planner.context); other kinds ignore these keys.
inline void UseTinyRnn(models::ModelConfig* c) {
  c->rnn.layers = 2;
  c->rnn.hidden = 8;
  c->rnn.horizon = c->planner.context;
}

}  // namespace plex::testing
