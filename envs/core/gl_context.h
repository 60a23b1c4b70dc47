// A headless GL context made current on the calling thread before each use.
#pragma once

namespace plex::envs {

class GlContext {
 public:
  GlContext(int width, int height);  // throws MujocoError when no context can be made
  ~GlContext();
  void MakeCurrent();
  static const char* Backend();

 private:
  struct State;
  State* s_;
};

}  // namespace plex::envs
