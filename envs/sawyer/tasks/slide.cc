// Tasks: plate-slide, plate-slide-side, plate-slide-back, plate-slide-back-side, coffee-push, coffee-pull, coffee-button.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {

void AddSlideTasks(std::vector<TaskEntry>* out) {}

}  // namespace plex::envs::sawyer
