// Small helpers over MuJoCo's C API: models from XML strings, ids that must exist, and error
// handlers that turn mju_error into exceptions (the default handler waits for Enter, then exits).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace plex::envs {

struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Installs the process-wide handlers once: errors throw MujocoError, warnings go to stderr
// (each distinct message at most a few times, so a long run does not drown its log).
void InstallMujocoHandlers();

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Compiles an MJCF document held in memory; `label` names it in errors.
ModelPtr LoadModelFromXml(const std::string& xml, const std::string& label);

// mj_name2id that throws with the model label when the name is missing.
int RequireId(const mjModel* m, mjtObj type, const std::string& name, const std::string& label);

// printf into a std::string, for MJCF with computed numbers in it.
std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace plex::envs
