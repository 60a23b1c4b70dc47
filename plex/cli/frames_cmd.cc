// plex frames --data PATH [--cameras ...] [--check]: the frame files that make lazy stores read
// a window with one pread (datasets/io/frame_file.h, docs/datasets.md "Frame files").
#include <cstdio>
#include <iostream>
#include <memory>

#include "datasets/io/frame_file.h"
#include "plex/cli/commands.h"
#include "plex/core/error.h"

namespace plex::cli {
namespace {

namespace ds = plex::datasets;

struct FramesOptions {
  std::string data;
  std::string codec = "zstd";
  ds::FrameFileOptions write;
  bool check = false;
};

std::string Keys(const std::vector<std::string>& keys) {
  std::string s;
  for (const auto& k : keys) s += (s.empty() ? "" : ",") + k;
  return s;
}

// every frame file present, current and whole (each frame read and checked)
int Check(const std::vector<std::string>& files) {
  int problems = 0;
  for (const auto& f : files) {
    const std::string path = ds::FrameFilePath(f);
    try {
      ds::FrameFile frames(path);
      const ds::FrameSource now = ds::CurrentSource(f);
      frames.CheckSource(f, now.names, now.lengths);
      frames.VerifyAll();
      std::printf("%s: ok (%zu trajectories, keys %s, %s, %.1f MiB, every frame checked)\n", path.c_str(),
                  frames.size(), Keys(frames.header().keys).c_str(), ds::FrameCodecName(frames.header().codec),
                  frames.header().file_bytes / 1048576.0);
    } catch (const plex::UserError& e) {
      std::fflush(stdout);
      std::cerr << "plex: " << e.what() << "\n";
      ++problems;
    }
  }
  if (problems == 0) return 0;
  std::cerr << "plex: " << problems << " of " << files.size() << " frame file(s) missing, stale or damaged\n";
  return 2;
}

int Frames(const FramesOptions& o) {
  const std::vector<std::string> files = ds::DatasetFiles(o.data);
  if (o.check) return Check(files);
  ds::FrameFileOptions write = o.write;
  write.codec = ds::ParseFrameCodec(o.codec);
  for (const auto& f : files) {
    const ds::FrameFileResult r = ds::WriteFrameFile(f, write);
    if (r.written)
      std::printf(
          "wrote %s (%lld trajector%s, %lld frames per key, %s, %.1f MiB of %.1f MiB of frames, in %.1f s, "
          "%.0f MiB/s of frames)\n",
          r.path.c_str(), static_cast<long long>(r.trajectories), r.trajectories == 1 ? "y" : "ies",
          static_cast<long long>(r.frames), ds::FrameCodecName(write.codec), r.bytes / 1048576.0,
          r.raw_bytes / 1048576.0, r.seconds, r.raw_bytes / 1048576.0 / std::max(r.seconds, 1e-9));
    else
      std::printf("skipped %s (up to date)\n", r.path.c_str());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

void AddFramesCommands(CLI::App& app, std::vector<Command>* out) {
  auto o = std::make_shared<FramesOptions>();
  o->write.progress = true;
  auto* cmd = app.add_subcommand(
      "frames", "frame files beside HDF5 datasets (<file>.frames): lazy stores read a window with one pread");
  cmd->add_option("--data", o->data, "an HDF5 file, or a directory of *.hdf5 / *.h5 files")->required();
  cmd->add_option("--cameras", o->write.keys,
                  "image keys to convert (corner_image or corner; default: every uint8 [N,H,W,3] obs/ key)")
      ->delimiter(',');
  cmd->add_option("--codec", o->codec,
                  "zstd: each image compressed on its own (~7x smaller on rendered scenes); raw: uncompressed "
                  "(a file stored otherwise is rebuilt)")
      ->check(CLI::IsMember({"zstd", "raw"}))
      ->capture_default_str();
  cmd->add_flag("--force", o->write.force, "rebuild frame files that are up to date");
  cmd->add_flag("--check", o->check, "write nothing: check every frame file is present, current and whole");
  cmd->add_flag("!--no-progress", o->write.progress, "no progress lines");
  out->push_back({cmd, [o] { return Frames(*o); }});
}

}  // namespace plex::cli
