// libFuzzer target: the Robomimic HDF5 reader (datasets/io/robomimic.h over datasets/io/hdf5.h),
// through the entry points `plex data inspect` and the trainer's TrajectoryStore use:
// IsMwLayout, opening (which validates every demo), FormatInspect, CheckAllDemos, Read of every demo
// (images, low-dim keys, actions, states, flags), ReadFrames and the masks. The input is a
// recipe for an HDF5 file (tests/fuzz/h5_recipe.h: any groups, datasets, dtypes, shapes,
// attributes and links, in a well-formed file; why not raw bytes is said there).
// It must read or throw plex::UserError; a crash, leak, hang, sanitizer report or any other
// exception type is a bug, and so is an HDF5 handle left open after the reader is gone, or
// an episode whose arrays disagree with its length (what the sampler indexes by).
// Reads beyond kReadBudget are skipped (a small file may declare a terabyte of fill values,
// which a reader rightly allocates); a size that overflows int64 must be refused.
// Corpus seeds: tests/fuzz/make-seeds.sh (recipes of `plex gen-data` files of tiny reach and
// Lift episodes, and of an h5py file in the layout robomimic's own tools write).
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/io/mw_layout.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/h5_recipe.h"

namespace {

using plex::datasets::DemoInfo;
using plex::datasets::Episode;
using plex::datasets::KeyInfo;
using plex::fuzz::DeclaredBytes;
using plex::fuzz::kReadBudget;

uint64_t ItemBytes(const KeyInfo& k) {
  return k.dtype == "uint8" ? 1 : 8;
}  // images stay bytes, the rest become doubles

bool IsImageKey(const KeyInfo& k) {
  return k.path.rfind("obs/", 0) == 0 && k.dtype == "uint8" && k.shape.size() == 4 && k.shape[3] == 3;
}

void CheckEpisode(const Episode& e, const DemoInfo& d, bool images_read) {
  const int64_t n = d.num_samples;
  if (e.name != d.name || e.length != n) __builtin_trap();
  for (const auto& [key, im] : e.images)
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

void ReadDemo(const plex::datasets::RobomimicReader& r, size_t i) {
  const DemoInfo& d = r.info().demos[i];
  plex::datasets::ReadOptions o;
  o.require_actions = false;
  o.read_states = true;
  // every obs key, as an image or a low-dim key, while the declared bytes fit the budget
  unsigned __int128 bytes = 0;
  bool overflow = false;
  for (const KeyInfo& k : d.keys) {
    const bool obs = k.path.rfind("obs/", 0) == 0;
    if (!obs && k.path != "actions" && k.path != "states" && k.path != "rewards" && k.path != "dones" &&
        k.path != "successes")
      continue;  // not read by Read()
    const bool too_big = plex::fuzz::OverflowsInt64(k.shape, ItemBytes(k));
    const unsigned __int128 b = DeclaredBytes(k.shape, ItemBytes(k));
    if (!obs) {  // read whenever present
      overflow |= too_big;
      bytes += b;
    } else if (too_big || bytes + b <= kReadBudget) {
      overflow |= too_big;
      bytes += b;
      (IsImageKey(k) ? o.image_keys : o.lowdim_keys).push_back(k.path.substr(4));
    }
  }
  if (bytes <= kReadBudget || overflow) {
    try {
      const Episode e = r.Read(i, o);
      if (overflow) __builtin_trap();  // a byte count past int64 must be refused, not allocated
      CheckEpisode(e, d, true);
    } catch (const plex::UserError&) {}
  }
  // the trainer's defaults (a lazy store: frames stay on disk): the camera must be an
  // image, actions are required
  unsigned __int128 trainer_bytes = 0;
  bool trainer_overflow = false;
  for (const char* key : {"obs/proprio", "actions", "rewards", "dones", "successes"})
    if (const KeyInfo* k = d.Find(key)) {
      trainer_bytes += DeclaredBytes(k->shape, ItemBytes(*k));
      trainer_overflow |= plex::fuzz::OverflowsInt64(k->shape, ItemBytes(*k));
    }
  if (trainer_bytes <= kReadBudget || trainer_overflow) {
    try {
      plex::datasets::ReadOptions t;
      t.image_keys = {"corner_image"};
      t.lowdim_keys = {"proprio"};
      t.read_images = false;
      const Episode e = r.Read(i, t);
      if (trainer_overflow) __builtin_trap();
      CheckEpisode(e, d, false);
    } catch (const plex::UserError&) {}
  }
  // frames on demand (lazy stores): the first, the last, and one past the end
  for (const KeyInfo& k : d.keys) {
    if (!IsImageKey(k) || DeclaredBytes({k.shape[1], k.shape[2], 3}, 1) > kReadBudget) continue;
    std::vector<uint8_t> frame(static_cast<size_t>(k.shape[1] * k.shape[2] * 3));
    for (int64_t start : {int64_t{0}, d.num_samples - 1, d.num_samples}) {
      try {
        r.ReadFrames(i, k.path.substr(4), start, 1, frame.data());
        if (start < 0 || start >= d.num_samples) __builtin_trap();  // out of range must be refused
      } catch (const plex::UserError&) {}
    }
  }
}

void Run(const std::string& path) {
  try {
    if (plex::datasets::IsMwLayout(path)) return;  // `plex data inspect` hands it to MwLayoutReader (mw_layout_fuzz.cc)
  } catch (const plex::UserError&) {}
  try {
    plex::datasets::RobomimicReader r(path);
    const auto& info = r.info();
    if (info.has_total && info.total != info.SumSamples()) __builtin_trap();
    (void)plex::datasets::FormatInspect(info, true);
    (void)plex::datasets::FormatInspect(info, false);
    (void)r.CheckAllDemos();  // the rest of `plex data inspect`
    for (size_t i = 0; i < r.size(); ++i) {
      if (info.demos[i].num_samples < 0) __builtin_trap();
      if (r.IndexOf(info.demos[i].name) < 0) __builtin_trap();
      ReadDemo(r, i);
    }
    for (const auto& [name, demos] : info.masks)
      for (size_t j : r.MaskIndices(name))
        if (j >= r.size()) __builtin_trap();
    if (!info.masks.count("no-such-mask")) {
      try {
        r.MaskIndices("no-such-mask");
        __builtin_trap();
      } catch (const plex::UserError&) {}
    }
  } catch (const plex::UserError&) {}
}

}  // namespace

PLEX_HDF5_FUZZ_TARGET(Run)
