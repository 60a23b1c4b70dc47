// Tasks: button-press, button-press-topdown, button-press-topdown-wall, button-press-wall, handle-press, handle-press-side, handle-pull, handle-pull-side, lever-pull, faucet-open, faucet-close, dial-turn.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {

void AddButtonHandleTasks(std::vector<TaskEntry>* out) {}

}  // namespace plex::envs::sawyer
