// libFuzzer target: the reader of the PLEX authors' Meta-World HDF5 layout
// (datasets/io/mw_layout.h), through the entry points `plex data inspect` and the trainer's
// TrajectoryStore use: IsMwLayout, opening (which validates every trajectory), Inspect, Read
// of every trajectory (with and without frames) and ReadFrames. The input is a recipe for an
// HDF5 file (tests/fuzz/h5_recipe.h: any groups, datasets, dtypes, shapes, attributes and
// links, in a well-formed file; why not raw bytes is said there).
// It must read or throw plex::UserError; a crash, leak, hang, sanitizer report or any other
// exception type is a bug, and so is an HDF5 handle left open after the reader is gone, or
// an episode whose arrays disagree with its length (what the sampler indexes by).
// Reads beyond kReadBudget are skipped (a small file may declare a terabyte of fill values,
// which a reader rightly allocates); a size that overflows int64 must be refused.
// Corpus seeds: tests/fuzz/make-seeds.sh (recipes of h5py files in the authors' layout).
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/io/hdf5.h"
#include "datasets/io/mw_layout.h"
#include "plex/core/error.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/h5_recipe.h"

namespace {

namespace h5 = plex::datasets::h5;
using plex::datasets::Episode;
using plex::fuzz::DeclaredBytes;
using plex::fuzz::kReadBudget;

// Declared bytes Read(i) would allocate for trajectory `name`: the frames, and doubles for
// every other key; and whether a byte count overflows int64.
struct Budget {
  unsigned __int128 lowdim = 0, frames = 0;
  bool lowdim_overflow = false, frames_overflow = false;
};

Budget Declared(const std::string& path, const std::string& name) {
  Budget b;
  h5::Handle f = h5::OpenFile(path, false);
  h5::Handle g = h5::OpenGroup(f.id(), name, path);
  for (const char* key : {"observations", "proprio_states", "actions", "rewards", "terminals", "full_states", "states",
                          "successes", "infos/goal", "infos/success"}) {
    if (!h5::Exists(g.id(), key)) continue;
    h5::Handle ds = h5::OpenDataset(g.id(), key, path);
    const auto info = h5::Info(ds.id());
    const bool frames = std::string(key) == "observations";
    const uint64_t item = frames ? 1 : 8;
    (frames ? b.frames_overflow : b.lowdim_overflow) |= plex::fuzz::OverflowsInt64(info.shape, item);
    (frames ? b.frames : b.lowdim) += DeclaredBytes(info.shape, item);
  }
  return b;
}

void CheckEpisode(const plex::datasets::MwLayoutReader& r, size_t i, const Episode& e, bool images_read) {
  const int64_t n = r.length(i);
  if (e.name != r.names()[i] || e.length != n) __builtin_trap();
  const auto& im = e.images.at("observations");
  if (im.height != r.height() || im.width != r.width()) __builtin_trap();
  if (images_read && static_cast<int64_t>(im.data.size()) != n * im.frame_bytes()) __builtin_trap();
  auto rows = [&](const plex::datasets::LowDim& v) {
    if (static_cast<int64_t>(v.data.size()) != n * v.dim) __builtin_trap();
  };
  for (const auto& [key, v] : e.lowdim) rows(v);
  rows(e.actions);
  rows(e.states);
  for (size_t s : {e.rewards.size(), e.dones.size(), e.successes.size()})
    if (s != 0 && static_cast<int64_t>(s) != n) __builtin_trap();
}

void Run(const std::string& path) {
  try {
    (void)plex::datasets::IsMwLayout(path);
  } catch (const plex::UserError&) {}
  try {
    plex::datasets::MwLayoutReader r(path);
    if (r.size() == 0 || r.names().size() != r.size()) __builtin_trap();
    (void)r.Inspect();
    for (size_t i = 0; i < r.size(); ++i) {
      if (r.length(i) < 0) __builtin_trap();
      Budget b;
      try {
        b = Declared(path, r.names()[i]);
      } catch (const plex::UserError&) {
        continue;  // the reader opened it; this second look is only for the budget
      }
      if (b.lowdim > kReadBudget && !b.lowdim_overflow) continue;  // large but valid: not for a fuzzer to allocate
      const bool frames = b.frames_overflow || b.frames + b.lowdim <= kReadBudget;
      try {
        const Episode e = r.Read(i, frames);
        if (b.lowdim_overflow || (frames && b.frames_overflow)) __builtin_trap();  // must be refused, not allocated
        CheckEpisode(r, i, e, frames);
      } catch (const plex::UserError&) {}
      // frames on demand (lazy stores): the first, the last, and one past the end
      if (DeclaredBytes({r.height(), r.width(), 3}, 1) > kReadBudget) continue;
      std::vector<uint8_t> frame(static_cast<size_t>(r.height() * r.width() * 3));
      for (int64_t start : {int64_t{0}, r.length(i) - 1, r.length(i)}) {
        try {
          r.ReadFrames(i, start, 1, frame.data());
          if (start < 0 || start >= r.length(i)) __builtin_trap();  // out of range must be refused
        } catch (const plex::UserError&) {}
      }
    }
  } catch (const plex::UserError&) {}
}

}  // namespace

PLEX_HDF5_FUZZ_TARGET(Run)
