// Tasks: bin-picking, hand-insert, box-close, pick-place, pick-place-wall, pick-out-of-hole, shelf-place.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {

void AddPickPlaceTasks(std::vector<TaskEntry>* out) {}

}  // namespace plex::envs::sawyer
