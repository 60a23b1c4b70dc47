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

}  // namespace plex::testing
