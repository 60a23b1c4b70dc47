// Precompiled for every torch target (see cmake/PlexTargets.cmake). Only headers that are
// stable and heavy belong here.
#pragma once
#include <torch/script.h>
#include <torch/torch.h>
#include <map>
#include <memory>
#include <string>
#include <vector>
