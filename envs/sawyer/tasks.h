// The Sawyer-style suite's task table: all 50 ML50 tasks, the 5 ML45 test (target) tasks first.
#pragma once

#include <string>
#include <vector>

#include "envs/sawyer/task.h"

namespace plex::envs::sawyer {

// The ML45 split by name: test (target) tasks and the 45 training tasks, in the paper's order.
const std::vector<std::string>& Ml45TestTasks();
const std::vector<std::string>& Ml45TrainTasks();

// Every registered task in ML50 order (test tasks first). Throws if a group registers a task
// twice or a name outside ML50.
const std::vector<TaskEntry>& Tasks();
const TaskEntry* FindTask(const std::string& name);

// Task families, one file each under envs/sawyer/tasks/; each appends its entries.
void AddPickPlaceTasks(std::vector<TaskEntry>* out);     // tasks/pick_place.cc
void AddToolTasks(std::vector<TaskEntry>* out);          // tasks/tools.cc
void AddPushTasks(std::vector<TaskEntry>* out);          // tasks/push.cc
void AddSlideTasks(std::vector<TaskEntry>* out);         // tasks/slide.cc
void AddDoorDrawerTasks(std::vector<TaskEntry>* out);    // tasks/door_drawer.cc
void AddButtonHandleTasks(std::vector<TaskEntry>* out);  // tasks/button_handle.cc

}  // namespace plex::envs::sawyer
