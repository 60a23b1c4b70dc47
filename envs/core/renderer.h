// Headless offscreen rendering of MuJoCo scenes. One Renderer owns its own GL context (OSMesa
// by default, EGL surfaceless with -DPLEX_RENDER_BACKEND=egl; never both in one binary) and its
// own mjrContext, so many environments can live in one process, each on any thread, without
// sharing GL state.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "envs/core/env.h"

namespace plex::envs {

class GlContext;  // backend-specific, see gl_context_*.cc

class Renderer {
 public:
  // Applies the fast-render settings to `m` (offscreen buffer = max_size, shadows, reflections
  // and skybox off) before building the GPU-side context.
  Renderer(mjModel* m, int max_width, int max_height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders camera `camera_id` (a fixed camera of the model) into `out`, flipped so that the
  // first row is the top of the picture. Width/height must not exceed the max size.
  void Render(const mjModel* m, mjData* d, int camera_id, int width, int height, Image* out);

  static const char* Backend();

 private:
  std::unique_ptr<GlContext> gl_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  std::vector<uint8_t> buffer_;
};

}  // namespace plex::envs
