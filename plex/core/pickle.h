// A restricted reader for Python pickles (protocols 0-4 as far as torch.save uses them),
// written for state_dicts saved by `torch.save` (plex/models/torch_save.h builds tensors from
// what it returns). Torch-free, so it can be fuzzed and run under ASan/UBSan on its own.
//
// Nothing is ever executed: GLOBAL only records a (module, name) pair, REDUCE records the call
// it would make, BUILD records the state it would set. The one exception is
// `collections.OrderedDict()`, which becomes a plain dict, because every state_dict is one
// (LibTorch's own unpickler turns it into None and then fails on SETITEMS).
//
// Objects live in one arena and refer to each other by index, so hostile input cannot build
// reference cycles or recursion deep enough to overflow the stack when it is freed; memory
// is bounded by a small multiple of the input size.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace plex::pickle {

enum class Kind { kNone, kBool, kInt, kFloat, kString, kBytes, kTuple, kList, kDict, kGlobal, kCall, kPersistentId };

const char* KindName(Kind kind);

struct Object {
  Kind kind = Kind::kNone;
  int64_t i = 0;           // kBool (0/1), kInt
  double f = 0;            // kFloat
  std::string s;           // kString, kBytes; kGlobal: "module.name"
  std::vector<int> items;  // kTuple/kList: elements; kDict: key, value, key, value...;
                           // kCall: callable, args; kPersistentId: the id object
  int state = -1;          // BUILD's argument, when one was applied (kDict, kCall)
};

struct Pickle {
  std::vector<Object> objects;
  int root = -1;
  size_t end = 0;  // offset just past STOP in the input

  const Object& at(int index) const { return objects.at(static_cast<size_t>(index)); }
};

// Parses one pickle starting at `offset` of `data`. Throws plex::UserError with the byte
// offset and the reason (unknown opcode, truncation, stack underflow, bad memo index, ...).
// `what` (usually a file name) prefixes messages.
Pickle Parse(std::string_view data, size_t offset = 0, const std::string& what = "pickle");

}  // namespace plex::pickle
