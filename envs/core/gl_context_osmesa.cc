// OSMesa backend: a software context rendering into a buffer we own.
#include <GL/osmesa.h>

#include <vector>

#include "envs/core/gl_context.h"
#include "envs/core/mujoco_util.h"

namespace plex::envs {

struct GlContext::State {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> buffer;
  int width = 0, height = 0;
};

GlContext::GlContext(int width, int height) : s_(new State) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         8,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         0};
  s_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!s_->ctx) {
    delete s_;
    throw MujocoError("OSMesa: cannot create a context (is libosmesa6 installed?)");
  }
  // the window-system buffer is only what makes the context current; MuJoCo draws offscreen
  s_->width = width;
  s_->height = height;
  s_->buffer.resize(static_cast<size_t>(width) * height * 4);
  MakeCurrent();
}

GlContext::~GlContext() {
  OSMesaDestroyContext(s_->ctx);
  delete s_;
}

void GlContext::MakeCurrent() {
  if (OSMesaGetCurrentContext() == s_->ctx) return;
  if (!OSMesaMakeCurrent(s_->ctx, s_->buffer.data(), GL_UNSIGNED_BYTE, s_->width, s_->height))
    throw MujocoError("OSMesa: OSMesaMakeCurrent failed");
}

void GlContext::Release() noexcept {}

const char* GlContext::Backend() { return "osmesa"; }

}  // namespace plex::envs
