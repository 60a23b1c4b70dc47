// Tasks: door-lock, door-unlock, door-open, door-close, drawer-open, drawer-close, window-open, window-close.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {

void AddDoorDrawerTasks(std::vector<TaskEntry>* out) {}

}  // namespace plex::envs::sawyer
