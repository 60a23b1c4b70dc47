// libFuzzer target: the restricted pickle reader (plex/core/pickle.h) on arbitrary bytes. It
// must parse or throw plex::UserError; a crash, leak, hang or sanitizer report is a bug.
// Corpus seeds: the data.pkl records of tests/data/torch_save/*.pt and the legacy files whole.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "plex/core/error.h"
#include "plex/core/pickle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  size_t offset = 0;
  // the legacy torch.save format is several pickles in a row: read as many as there are
  for (int k = 0; k < 8 && offset < size; ++k) {
    try {
      const plex::pickle::Pickle p = plex::pickle::Parse(bytes, offset, "fuzz");
      if (p.end <= offset || p.end > size) __builtin_trap();  // progress, inside the input
      if (p.root < 0 || static_cast<size_t>(p.root) >= p.objects.size()) __builtin_trap();
      for (const auto& o : p.objects)
        for (int i : o.items)
          if (i < 0 || static_cast<size_t>(i) >= p.objects.size()) __builtin_trap();
      offset = p.end;
    } catch (const plex::UserError&) {
      break;
    }
  }
  return 0;
}
