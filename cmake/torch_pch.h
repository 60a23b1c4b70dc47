// Precompiled for every torch target (see cmake/PlexTargets.cmake). Only headers that are
// stable and heavy belong here.
#pragma once
#include <torch/torch.h>
#include <torch/script.h>
#include <map>
#include <memory>
#include <string>
#include <vector>
