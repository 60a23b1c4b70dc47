#include "envs/panda/tasks.h"

namespace plex::envs::panda {

const std::vector<TaskEntry>& Tasks() {
  // registration order is listing order; a task lands by adding its row here
  static const std::vector<TaskEntry> table = [] {
    std::vector<TaskEntry> t;
    t.push_back(LiftEntry());
    t.push_back(StackEntry());
    t.push_back(DoorEntry());
    t.push_back(NutAssemblyRoundEntry());
    t.push_back(NutAssemblySquareEntry());
    t.push_back(PickPlaceBreadEntry());
    t.push_back(PickPlaceCanEntry());
    t.push_back(PickPlaceMilkEntry());
    t.push_back(PickPlaceCerealEntry());
    return t;
  }();
  return table;
}

const TaskEntry* FindTask(const std::string& name) { return FindEntry(Tasks(), name); }

}  // namespace plex::envs::panda
