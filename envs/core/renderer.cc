#include "envs/core/renderer.h"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "envs/core/gl_context.h"
#include "envs/core/mujoco_util.h"

namespace plex::envs {

Renderer::Renderer(mjModel* m, int max_width, int max_height) {
  InstallMujocoHandlers();
  // llvmpipe rasterising on the calling thread is faster for tiny images than its thread pool
  // (measured in bench_envs) and lets parallel envs scale; a user's own setting wins. Mesa
  // reads it when the first context is created.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
  // the offscreen buffer is what we read back: keep it at the image size, no MSAA
  m->vis.global.offwidth = max_width;
  m->vis.global.offheight = max_height;
  m->vis.quality.offsamples = 0;
  m->vis.quality.shadowsize = 0;
  gl_ = std::make_unique<GlContext>(max_width, max_height);
  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(m, &scene_, 2000);
  // shadows, reflections and the skybox cost far more than the scene itself at 84x84
  scene_.flags[mjRND_SHADOW] = 0;
  scene_.flags[mjRND_REFLECTION] = 0;
  scene_.flags[mjRND_SKYBOX] = 0;
  mjr_makeContext(m, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) throw MujocoError("renderer: offscreen buffer unavailable");
  buffer_.resize(static_cast<size_t>(max_width) * max_height * 3);
  gl_->Release();  // the env may be stepped on another thread than the one that built it
}

Renderer::~Renderer() {
  // never throw from here: if the context cannot be made current (it is current on a thread
  // that still runs), leak its GPU-side objects rather than terminate
  try {
    gl_->MakeCurrent();
    mjr_freeContext(&context_);
    gl_->Release();
  } catch (const std::exception&) {}
  mjv_freeScene(&scene_);
}

void Renderer::Render(const mjModel* m, mjData* d, int camera_id, int width, int height, Image* out) {
  if (width > context_.offWidth || height > context_.offHeight)
    throw std::invalid_argument("renderer: " + std::to_string(width) + "x" + std::to_string(height) +
                                " exceeds the offscreen buffer " + std::to_string(context_.offWidth) + "x" +
                                std::to_string(context_.offHeight));
  gl_->MakeCurrent();
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera_id;
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport = {0, 0, width, height};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(buffer_.data(), nullptr, viewport, &context_);
  gl_->Release();
  // GL reads rows bottom-first; flip so row 0 is the top (no horizontal mirror either)
  out->height = height;
  out->width = width;
  out->rgb.resize(static_cast<size_t>(width) * height * 3);
  const size_t row = static_cast<size_t>(width) * 3;
  for (int r = 0; r < height; ++r) std::memcpy(out->rgb.data() + r * row, buffer_.data() + (height - 1 - r) * row, row);
}

const char* Renderer::Backend() { return GlContext::Backend(); }

}  // namespace plex::envs
