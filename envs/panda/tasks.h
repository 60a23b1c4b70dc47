// The Panda-style suite's task table: the paper's 9 Robosuite tasks.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/panda/task.h"

namespace plex::envs::panda {

const std::vector<TaskEntry>& Tasks();
const TaskEntry* FindTask(const std::string& name);

// Table rows, one function per task file.
TaskEntry LiftEntry();
TaskEntry StackEntry();
TaskEntry DoorEntry();
TaskEntry NutAssemblyRoundEntry();
TaskEntry NutAssemblySquareEntry();
TaskEntry PickPlaceBreadEntry();
TaskEntry PickPlaceCanEntry();
TaskEntry PickPlaceMilkEntry();
TaskEntry PickPlaceCerealEntry();

}  // namespace plex::envs::panda
