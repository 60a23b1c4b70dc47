// The cameras of an environment: the observation views at the training image size, and
// pictures for people at any size and camera (a renderer of their own, made on demand, so a
// large video frame never changes the training renderer).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/core/renderer.h"

namespace plex::envs {

class CameraRig {
 public:
  explicit CameraRig(std::string label) : label_(std::move(label)) {}

  // Observation views: validates every name against the model (an unknown one is a UserError
  // listing `known`) and builds the renderer. Without this call Observe() renders nothing.
  void SetViews(mjModel* m, const std::vector<std::string>& cameras, int image_size,
                const std::vector<std::string>& known);
  bool rendering() const { return renderer_ != nullptr; }

  // One image per view, in SetViews order.
  void Observe(mjModel* m, mjData* d, std::vector<Image>* out);
  // Any camera of the model at any size.
  Image Render(mjModel* m, mjData* d, const std::string& camera, int height, int width);

 private:
  std::string label_;
  int size_ = 0;
  std::vector<int> ids_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Renderer> display_;
  int display_w_ = 0, display_h_ = 0;
};

// Flat MuJoCo state (time, qpos, qvel, act, mocap pos, mocap quat), datasets' `states` key.
std::vector<double> FlatSimState(const mjModel* m, const mjData* d);

}  // namespace plex::envs
