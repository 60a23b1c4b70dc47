// A headless GL context made current on the calling thread before each use.
#pragma once

namespace plex::envs {

class GlContext {
 public:
  GlContext(int width, int height);  // throws MujocoError when no context can be made
  ~GlContext();
  void MakeCurrent();
  // Lets another thread make the context current next (EGL allows a context to be current on
  // one thread at a time; OSMesa does not care, so there it is a no-op).
  void Release() noexcept;
  static const char* Backend();

 private:
  struct State;
  State* s_;
};

}  // namespace plex::envs
