// Random observations for the deployment tests and the deploy-only program: one RGB image of
// size x size (uniform bytes) and `proprio` standard-normal values, drawn from `rng` in that order.
#pragma once

#include <cstdint>
#include <random>

#include "envs/core/env.h"

namespace plex::testing {

inline envs::Observation RandomObservation(std::mt19937* rng, int size, int proprio) {
  envs::Observation o;
  envs::Image img;
  img.height = img.width = size;
  img.rgb.resize(static_cast<size_t>(size) * size * 3);
  for (auto& b : img.rgb) b = static_cast<uint8_t>((*rng)() % 256);
  o.images.push_back(std::move(img));
  std::normal_distribution<double> n;
  for (int i = 0; i < proprio; ++i) o.proprio.push_back(n(*rng));
  return o;
}

}  // namespace plex::testing
