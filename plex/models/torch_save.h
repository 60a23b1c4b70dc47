// Files in the format of Python's `torch.save` for dicts of tensors: what the authors' trainer
// writes with `torch.save(model.state_dict())` (an OrderedDict with a `_metadata` attribute),
// and plain dicts. Both serializations are read: the zip archive (torch >= 1.6's default) and
// the legacy stream (`_use_new_zipfile_serialization=False`). The pickle is interpreted by
// plex/core/pickle.h, which executes nothing; tensors are rebuilt from their storages with
// every offset, size and stride checked against the storage first.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "plex/models/batch.h"

namespace plex::models {

struct TensorDictFile {
  TensorMap tensors;
  std::vector<std::string> order;  // keys in the file's order (state_dict order)
  std::string format;              // "zip" | "legacy"
};

// Reads a torch.save'd dict[str, Tensor] onto the CPU. Anything else (another object, a
// non-string key, a value that is not a tensor, a storage that is too short, a truncated or
// corrupt file) is a UserError naming the file and, where there is one, the key.
TensorDictFile ReadTensorDictFile(const std::string& path);
TensorMap LoadTensorDict(const std::string& path);  // ReadTensorDictFile(path).tensors

// Writes a plain dict[str, Tensor] that Python's torch.load reads (zip format), atomically.
// Keys listed in `order` come first, in that order (a state_dict's order carries meaning:
// the reference's camera order is its obs_nets order); the rest follow sorted.
void SaveTensorDict(const TensorMap& tensors, const std::string& path, const std::vector<std::string>& order = {});

}  // namespace plex::models
