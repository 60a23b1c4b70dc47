// EGL backend: Mesa's surfaceless platform, no display and no surface needed.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "envs/core/gl_context.h"
#include "envs/core/mujoco_util.h"

namespace plex::envs {

struct GlContext::State {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
};

GlContext::GlContext(int width, int height) : s_(new State) {
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_display) throw MujocoError("EGL: eglGetPlatformDisplayEXT is missing");
  s_->display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (s_->display == EGL_NO_DISPLAY || !eglInitialize(s_->display, &major, &minor))
    throw MujocoError("EGL: cannot initialise the surfaceless display");
  const EGLint config_attribs[] = {EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_STENCIL_SIZE,
                                   8,
                                   EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig config;
  EGLint n = 0;
  if (!eglChooseConfig(s_->display, config_attribs, &config, 1, &n) || n < 1)
    throw MujocoError("EGL: no matching config");
  eglBindAPI(EGL_OPENGL_API);
  s_->ctx = eglCreateContext(s_->display, config, EGL_NO_CONTEXT, nullptr);
  if (s_->ctx == EGL_NO_CONTEXT) throw MujocoError("EGL: cannot create a context");
  MakeCurrent();
}

GlContext::~GlContext() {
  Release();
  eglDestroyContext(s_->display, s_->ctx);
  delete s_;
}

void GlContext::MakeCurrent() {
  if (eglGetCurrentContext() == s_->ctx) return;
  if (!eglMakeCurrent(s_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, s_->ctx))
    throw MujocoError("EGL: eglMakeCurrent failed");
}

void GlContext::Release() noexcept {
  if (eglGetCurrentContext() == s_->ctx) eglMakeCurrent(s_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

const char* GlContext::Backend() { return "egl"; }

}  // namespace plex::envs
