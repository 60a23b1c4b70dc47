// Helpers shared by the dataset tests: temporary directories, tiny synthetic episodes, and the
// system python with h5py (the tests that need it skip when it is missing).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "datasets/io/episode.h"
#include "tests/temp_dir.h"

namespace plex::testing {

// A synthetic episode: `n` steps of h x w RGB frames whose pixels encode (step, row, col), a
// 3-D proprio, 2-D actions and per-step flags; success from step `first_success` on.
inline datasets::Episode TinyEpisode(const std::string& name, int64_t n, int h = 6, int w = 8, int first_success = -1,
                                     int salt = 0) {
  datasets::Episode e;
  e.name = name;
  e.length = n;
  auto& im = e.images["corner_image"];
  im.height = h;
  im.width = w;
  for (int64_t t = 0; t < n; ++t)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) im.data.push_back(static_cast<uint8_t>((t * 7 + y * 3 + x + c * 50 + salt) % 251));
  auto& p = e.lowdim["proprio"];
  p.dim = 3;
  for (int64_t t = 0; t < n; ++t)
    for (int d = 0; d < 3; ++d) p.data.push_back(t + 0.25 * d + salt);
  e.actions.dim = 2;
  for (int64_t t = 0; t < n; ++t) {
    e.actions.data.push_back(-0.5 + 0.01 * t);
    e.actions.data.push_back(0.1 * salt);
  }
  e.states.dim = 4;
  for (int64_t t = 0; t < 4 * n; ++t) e.states.data.push_back(1e-9 * t + salt);
  for (int64_t t = 0; t < n; ++t) {
    const bool s = first_success >= 0 && t >= first_success;
    e.rewards.push_back(s ? 1.0 : 0.0);
    e.successes.push_back(s);
    e.dones.push_back(t == n - 1);
  }
  e.success = first_success >= 0;
  e.model_file = "<mujoco/>";
  return e;
}

// "/usr/bin/python3" when it imports h5py, "" otherwise.
inline std::string PythonWithH5py() {
  static const std::string p =
      std::system("/usr/bin/python3 -c 'import h5py, numpy' > /dev/null 2>&1") == 0 ? "/usr/bin/python3" : "";
  return p;
}

// Runs a python script (text) with arguments; returns the exit status.
inline int RunPython(const TempDir& dir, const std::string& script, const std::string& args) {
  const std::string path = dir / "script.py";
  std::ofstream(path) << script;
  return std::system((PythonWithH5py() + " " + path + " " + args + " > " + (dir / "py.log") + " 2>&1").c_str());
}

inline std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace plex::testing
