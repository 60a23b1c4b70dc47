// Pictures and videos of episodes for people (OpenCV; no torch): labelled MP4s and picture
// strips, written atomically (plex/core/files.h). Used by `plex envs render` and the
// evaluator's episode videos. Lives in its own library (plex::envs_video) so that the task
// suites themselves do not depend on OpenCV.
#pragma once

#include <string>
#include <vector>

#include "envs/core/env.h"

namespace plex::envs {

// Label colours: white text, green "success", red "failure".
enum class LabelColor { kPlain, kSuccess, kFailure };

struct LabelledFrame {
  Image image;  // RGB, all frames of a video the same size
  std::string label;
  LabelColor color = LabelColor::kPlain;
};

// An MP4 (mp4v) of `frames` at `fps`, each frame's label drawn at the top left. UserError
// naming `path` when it cannot be written or the frames differ in size.
void WriteLabelledVideo(const std::string& path, const std::vector<LabelledFrame>& frames, double fps = 40.0);

// A PNG of `frames` side by side, each with its label, and `title` drawn over the strip.
void WriteLabelledStrip(const std::string& path, const std::vector<LabelledFrame>& frames, const std::string& title,
                        LabelColor title_color);

}  // namespace plex::envs
