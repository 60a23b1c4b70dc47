#include "envs/video.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <filesystem>

#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex::envs {
namespace {

namespace fs = std::filesystem;

cv::Mat ToBgr(const Image& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Scalar Bgr(LabelColor c) {
  switch (c) {
    case LabelColor::kSuccess:
      return {40, 200, 40};
    case LabelColor::kFailure:
      return {40, 40, 220};
    default:
      return {255, 255, 255};
  }
}

void Label(cv::Mat& frame, const std::string& text, LabelColor color) {
  const double scale = frame.cols / 512.0;
  cv::putText(frame, text, {6, static_cast<int>(22 * scale) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.6 * scale, Bgr(color),
              std::max(1, static_cast<int>(2 * scale)));
}

// OpenCV picks the container from the file name, so the temporary of WriteAtomically
// ("x.mp4.tmp-PID") gets the real extension while being written, then takes the tmp name.
void WriteWithExtension(const std::string& path, const std::function<void(const std::string&)>& write) {
  WriteAtomically(path, [&](const std::string& tmp) {
    const std::string named = tmp + fs::path(path).extension().string();
    try {
      write(named);
      fs::rename(named, tmp);
    } catch (...) {
      std::error_code ec;
      fs::remove(named, ec);
      throw;
    }
  });
}

}  // namespace

void WriteLabelledVideo(const std::string& path, const std::vector<LabelledFrame>& frames, double fps) {
  if (frames.empty()) throw UserError(path + ": no frames to write");
  const int w = frames[0].image.width, h = frames[0].image.height;
  WriteWithExtension(path, [&](const std::string& tmp) {
    cv::VideoWriter writer(tmp, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, {w, h});
    if (!writer.isOpened()) throw UserError(path + ": cannot open a video writer");
    for (const auto& f : frames) {
      if (f.image.width != w || f.image.height != h)
        throw UserError(path + ": frame of " + std::to_string(f.image.width) + "x" + std::to_string(f.image.height) +
                        " in a " + std::to_string(w) + "x" + std::to_string(h) + " video");
      cv::Mat m = ToBgr(f.image);
      Label(m, f.label, f.color);
      writer.write(m);
    }
    writer.release();
  });
}

void WriteLabelledStrip(const std::string& path, const std::vector<LabelledFrame>& frames, const std::string& title,
                        LabelColor title_color) {
  if (frames.empty()) throw UserError(path + ": no frames to write");
  std::vector<cv::Mat> picks;
  for (const auto& f : frames) {
    cv::Mat m = ToBgr(f.image);
    Label(m, f.label, f.color);
    picks.push_back(m);
  }
  cv::Mat strip;
  cv::hconcat(picks, strip);
  Label(strip, title, title_color);
  WriteWithExtension(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, strip)) throw UserError(path + ": cannot write the picture");
  });
}

}  // namespace plex::envs
