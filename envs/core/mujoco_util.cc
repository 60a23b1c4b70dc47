#include "envs/core/mujoco_util.h"

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>

namespace plex::envs {
namespace {

void ThrowingError(const char* msg) { throw MujocoError(std::string("MuJoCo error: ") + msg); }

void LoggingWarning(const char* msg) {
  static std::mutex mu;
  static std::map<std::string, int> seen;
  std::lock_guard<std::mutex> lock(mu);
  int& n = seen[msg];
  if (++n <= 3) std::fprintf(stderr, "MuJoCo warning: %s%s\n", msg, n == 3 ? " (further repeats hidden)" : "");
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowingError;
    mju_user_warning = LoggingWarning;
  });
}

ModelPtr LoadModelFromXml(const std::string& xml, const std::string& label) {
  InstallMujocoHandlers();
  // the XML goes through a virtual file system so nothing touches the disk
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw MujocoError(label + ": cannot allocate the in-memory MJCF file");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (!m) throw MujocoError(label + ": MJCF does not compile: " + err);
  return ModelPtr(m);
}

int RequireId(const mjModel* m, mjtObj type, const std::string& name, const std::string& label) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw MujocoError(label + ": the model has no " + mju_type2Str(type) + " named '" + name + "'");
  return id;
}

std::string Fmt(const char* fmt, ...) {
  va_list args, again;
  va_start(args, fmt);
  va_copy(again, args);
  std::string out(std::vsnprintf(nullptr, 0, fmt, args), '\0');
  std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  va_end(again);
  va_end(args);
  return out;
}

}  // namespace plex::envs
