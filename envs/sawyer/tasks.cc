#include "envs/sawyer/tasks.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace plex::envs::sawyer {

const std::vector<std::string>& Ml45TestTasks() {
  static const std::vector<std::string> names{"door-lock", "door-unlock", "hand-insert", "bin-picking", "box-close"};
  return names;
}

const std::vector<std::string>& Ml45TrainTasks() {
  static const std::vector<std::string> names{"assembly",
                                              "basketball",
                                              "button-press-topdown",
                                              "button-press-topdown-wall",
                                              "button-press",
                                              "button-press-wall",
                                              "coffee-button",
                                              "coffee-pull",
                                              "coffee-push",
                                              "dial-turn",
                                              "disassemble",
                                              "door-close",
                                              "door-open",
                                              "drawer-close",
                                              "drawer-open",
                                              "faucet-open",
                                              "faucet-close",
                                              "hammer",
                                              "handle-press-side",
                                              "handle-press",
                                              "handle-pull-side",
                                              "handle-pull",
                                              "lever-pull",
                                              "peg-insert-side",
                                              "pick-place-wall",
                                              "pick-out-of-hole",
                                              "reach",
                                              "push-back",
                                              "push",
                                              "pick-place",
                                              "plate-slide",
                                              "plate-slide-side",
                                              "plate-slide-back",
                                              "plate-slide-back-side",
                                              "peg-unplug-side",
                                              "soccer",
                                              "stick-push",
                                              "stick-pull",
                                              "push-wall",
                                              "reach-wall",
                                              "shelf-place",
                                              "sweep-into",
                                              "sweep",
                                              "window-open",
                                              "window-close"};
  return names;
}

const std::vector<TaskEntry>& Tasks() {
  static const std::vector<TaskEntry> table = [] {
    std::vector<TaskEntry> all;
    AddPickPlaceTasks(&all);
    AddToolTasks(&all);
    AddPushTasks(&all);
    AddSlideTasks(&all);
    AddDoorDrawerTasks(&all);
    AddButtonHandleTasks(&all);
    // ML50 order: the test tasks first, then the training tasks
    std::map<std::string, int> rank;
    for (const auto& n : Ml45TestTasks()) rank[n] = static_cast<int>(rank.size());
    for (const auto& n : Ml45TrainTasks()) rank[n] = static_cast<int>(rank.size());
    std::map<std::string, int> seen;
    for (const auto& e : all) {
      if (!rank.count(e.name)) throw std::logic_error("sawyer task table: '" + e.name + "' is not an ML50 task");
      if (seen[e.name]++) throw std::logic_error("sawyer task table: '" + e.name + "' is registered twice");
    }
    std::sort(all.begin(), all.end(),
              [&](const TaskEntry& a, const TaskEntry& b) { return rank[a.name] < rank[b.name]; });
    return all;
  }();
  return table;
}

const TaskEntry* FindTask(const std::string& name) { return FindEntry(Tasks(), name); }

}  // namespace plex::envs::sawyer
