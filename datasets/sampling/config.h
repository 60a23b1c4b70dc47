// Strict-YAML configs of the datasets component (plex/core/config.h): which files, which keys,
// how windows and goals are drawn, the split, the mixture, the loader threads. No torch.
//
//   data:
//     context: 30            # K
//     lookahead: 1           # L; windows hold K + L frames
//     batch_size: 256
//     goal_style: first-success   # first-success | random-success | random-next | random-last | blank
//     goal_n: 10             # N of random-next / random-last
//     goal_source: other     # other (another trajectory of the same task) | same (the window's own
//                            #   trajectory: what the authors' sampler does for video data)
//     valid_fraction: 0.1
//     seed: 0
//     threads: 2             # background batch-assembly threads (0: assemble on the caller)
//     return_scale: 1        # returns-to-go are divided by this (the DT's `scale`); used only when
//                            # the model has condition_on_returns
//     reward_type: native    # rewards the returns sum: native (the data's) | sparse (0 on success
//                            # steps, -1 otherwise; the reference's), see datasets/io/returns.h
//     return_discount: 1     # g in (0, 1]: R_t = r_t + g R_{t+1}; g < 1 adds the reference's
//                            # absorbing tail (its Robosuite runs: sparse, 0.999)
//     prefetch: 4            # batches ready ahead
//     datasets:
//       - {path: data/video, modality: video, weight: 1}
//       - {path: data/play/door-lock.hdf5, modality: visuomotor, weight: 1, max_per_task: 75}
#pragma once

#include <string>
#include <vector>

#include "plex/core/config.h"

namespace plex::datasets {

struct DatasetConfig {
  std::string path;                       // an .hdf5 file, or a directory of them (one per task)
  std::string format = "auto";            // auto | robomimic | mw (the authors' Meta-World layout)
  std::vector<std::string> image_keys;    // obs keys of the cameras; default corner_image (mw: observations)
  std::vector<std::string> camera_names;  // Batch.obs names, same order; default: key minus "_image" (mw: corner)
  std::vector<std::string>
      proprio_keys;               // low-dim obs keys concatenated into proprio; default proprio (mw: proprio_states)
  std::string modality = "full";  // video (images + goal) | visuomotor (images, proprio, actions;
                                  //   no task, blank goal) | full (everything)
  double weight = 1.0;            // mixture weight (> 0)
  int max_per_task = 0;           // cap on training trajectories per task (0: all)
  std::string filter_key;         // robomimic mask to read (e.g. 20_percent); empty: every demo
  std::string split = "seeded";   // seeded (valid_fraction, seed) | file (mask/train, mask/valid)
                                  // | train (every trajectory trains) | valid (every one is held
                                  //   out: a validation set of separate episodes)
  bool lazy = false;              // keep frames on disk, read windows by hyperslab
  std::string task;               // task name; default env_args.env_name (mw: metadata task or file stem)

  template <class A>
  void Serialize(A* a) {
    a->Visit("path", &path, Required());
    a->Visit("format", &format, {"auto", "robomimic", "mw"});
    a->Visit("image_keys", &image_keys, NonEmptyList{});
    a->Visit("camera_names", &camera_names, NonEmptyList{});
    a->Visit("proprio_keys", &proprio_keys);
    a->Visit("modality", &modality, {"video", "visuomotor", "full"});
    a->Visit("weight", &weight, Above(0));
    a->Visit("max_per_task", &max_per_task, AtLeast(0));
    a->Visit("filter_key", &filter_key);
    a->Visit("split", &split, {"seeded", "file", "train", "valid"});
    a->Visit("lazy", &lazy);
    a->Visit("task", &task);
  }
  void Check(ConfigChecker* c) const;
  // `where` is "FILE" or "FILE: datasets[i]"; keys are named as in the dataset's own map
  void Validate(const std::string& where) const;
};

struct SamplerConfig {
  int context = 30;
  int lookahead = 1;
  int batch_size = 256;
  std::string goal_style = "first-success";
  int goal_n = 10;
  std::string goal_source = "other";
  double valid_fraction = 0.1;
  uint64_t seed = 0;
  int threads = 2;
  int prefetch = 4;
  double return_scale = 1.0;  // Batch::returns = (return-to-go at t) / return_scale
  // the returns-to-go (datasets/io/returns.h); deployment must use the same pair (eval.reward_type,
  // eval.return_discount)
  std::string reward_type = "native";  // native | sparse
  double return_discount = 1.0;        // (0, 1]; 1: undiscounted suffix sums
  std::vector<DatasetConfig> datasets;

  template <class A>
  void Serialize(A* a) {
    a->Visit("context", &context, AtLeast(1));
    a->Visit("lookahead", &lookahead, AtLeast(0));
    a->Visit("batch_size", &batch_size, AtLeast(1));
    a->Visit("goal_style", &goal_style, {"first-success", "random-success", "random-next", "random-last", "blank"});
    a->Visit("goal_n", &goal_n, AtLeast(1));
    a->Visit("goal_source", &goal_source, {"other", "same"});
    a->Visit("valid_fraction", &valid_fraction, AtLeast(0) & Below(1));
    a->Visit("seed", &seed);
    a->Visit("threads", &threads, AtLeast(0));
    a->Visit("prefetch", &prefetch, AtLeast(1));
    a->Visit("return_scale", &return_scale, Above(0));
    a->Visit("reward_type", &reward_type, {"native", "sparse"});
    a->Visit("return_discount", &return_discount, Above(0) & AtMost(1));
    a->Visit("datasets", &datasets);
  }
  // A sampler config as it sits in a run config: keys are named data.*.
  void Validate(const std::string& where) const;
  int window() const { return context + lookahead; }
};

// Reads the `data:` section of a YAML file (or the whole file without one) and validates it;
// errors name the keys as the file spells them (data.batch_size, or batch_size without data:).
SamplerConfig LoadSamplerConfig(const std::string& file);

}  // namespace plex::datasets
