// Tasks: basketball, assembly, disassemble, peg-insert-side, peg-unplug-side, hammer, stick-push, stick-pull.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {

void AddToolTasks(std::vector<TaskEntry>* out) {}

}  // namespace plex::envs::sawyer
