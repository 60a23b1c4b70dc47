// Datasets benchmark: sampled windows per second and resident memory for an 84x84 image
// dataset (in RAM, lazy from HDF5, lazy from its frame file, raw and zstd, from the page cache
// and from disk), and planner-batch time with and without the embedding cache (batch assembly +
// the frozen encoder's forward, vs assembly from cached features).
// Usage: bench_datasets [--demos N] [--length T | --data FILE.hdf5] [--batch B] [--batches N]
//                       [--config MODEL.yaml] [--dir DIR]
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "datasets/io/frame_file.h"
#include "datasets/io/robomimic.h"
#include "datasets/sampling/embedding_cache.h"
#include "datasets/sampling/sampler.h"
#include "plex/core/runtime.h"
#include "plex/models/config.h"
#include "plex/models/image_encoder.h"

namespace {

namespace ds = plex::datasets;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A /proc/self/status memory line ("VmRSS", "VmHWM") in MiB, 0 when absent.
double StatusMiB(const std::string& key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) / 1024.0;
  return 0;
}
double RssMiB() { return StatusMiB("VmRSS"); }

ds::Episode SyntheticEpisode(int index, int64_t n) {
  ds::Episode e;
  e.name = "demo_" + std::to_string(index);
  e.length = n;
  auto& im = e.images["corner_image"];
  im.height = im.width = 84;
  im.data.resize(static_cast<size_t>(n * 84 * 84 * 3));
  uint32_t x = 12345u + index;
  for (size_t i = 0; i < im.data.size(); ++i) {
    // smooth gradients plus 3 bits of noise a byte: compresses far worse than rendered scenes
    // (gzip 1.3x, zstd 1.3x; gen-data's renders 4-7x), the pessimistic case for the codecs
    x = x * 1664525u + 1013904223u;
    im.data[i] = static_cast<uint8_t>((i / 3 % 84) + (i / 252 % 84) + (x >> 29) + index);
  }
  auto& p = e.lowdim["proprio"];
  p.dim = 8;
  p.data.assign(static_cast<size_t>(n * 8), 0.1);
  e.actions.dim = 4;
  e.actions.data.assign(static_cast<size_t>(n * 4), 0.2);
  e.successes.assign(static_cast<size_t>(n), 0);
  for (int64_t t = n - 10; t < n; ++t) e.successes[t] = 1;
  return e;
}

// Peak resident memory since the last ResetPeakRss (VmHWM).
double PeakRssMiB() { return StatusMiB("VmHWM"); }
void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// Drops a file's pages from the page cache (clean pages only: the file was fsync'd).
void DropFromPageCache(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
}

// Share of a file's pages in the page cache (mincore of a mapping; the mapping reads nothing).
double CachedShare(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return -1;
  const size_t size = std::filesystem::file_size(path), page = ::sysconf(_SC_PAGESIZE);
  void* m = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) return -1;
  std::vector<unsigned char> in((size + page - 1) / page);
  double share = -1;
  if (::mincore(m, size, in.data()) == 0)
    share = std::count_if(in.begin(), in.end(), [](unsigned char c) { return c & 1; }) / double(in.size());
  ::munmap(m, size);
  return share;
}

// Random windows of 31 frames read by the store alone (no batch assembly) on `threads` threads,
// per second.
double ReadsPerSecond(const ds::TrajectoryStore& s, int windows, int threads) {
  std::atomic<int> next{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k)
    pool.emplace_back([&, k] {
      std::mt19937_64 rng(7 + k);
      std::vector<uint8_t> buf(31 * s.height() * s.width() * 3);
      while (next++ < windows) {
        const size_t t = rng() % s.size();
        const int64_t start = static_cast<int64_t>(rng() % (s.traj(t).length - 30));
        s.CopyFrames(t, 0, start, 31, buf.data());
      }
    });
  for (auto& t : pool) t.join();
  return windows / Seconds(t0);
}

// The disk without the page cache: random reads of a window's bytes (`window` bytes, rounded out
// to 4 KiB) with O_DIRECT on `threads` threads, per second. -1 when O_DIRECT is refused (tmpfs).
double DirectReadsPerSecond(const std::string& path, uint64_t window, int windows, int threads) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECT);
  if (fd < 0) return -1;
  const uint64_t size = std::filesystem::file_size(path), bytes = (window + 8191) / 4096 * 4096;
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  const auto t0 = Clock::now();
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k)
    pool.emplace_back([&, k] {
      std::mt19937_64 rng(11 + k);
      void* buf = nullptr;
      if (::posix_memalign(&buf, 4096, bytes) != 0) return;
      while (next++ < windows) {
        const uint64_t at = rng() % (size - bytes) / 4096 * 4096;
        if (::pread(fd, buf, bytes, static_cast<off_t>(at)) != static_cast<ssize_t>(bytes)) failed = true;
      }
      std::free(buf);
    });
  for (auto& t : pool) t.join();
  const double rate = windows / Seconds(t0);
  ::close(fd);
  return failed ? -1 : rate;
}

double WindowsPerSecond(std::shared_ptr<const ds::WindowSampler> s, int threads, int batches) {
  ds::BatchLoader loader(s, ds::Split::kTrain, threads, 4);
  loader.Next();  // warm-up
  const auto t0 = Clock::now();
  for (int i = 0; i < batches; ++i) loader.Next();
  return batches * s->config().batch_size / Seconds(t0);
}

}  // namespace

int main(int argc, char** argv) {
  int demos = 40, length = 150, batch = 32, batches = 20;
  std::string data;
  std::string config = std::string(PLEX_SOURCE_DIR) + "/experiments/configs/metaworld_cpu.yaml";
  std::string parent = std::filesystem::temp_directory_path().string();
  CLI::App app{"sampled windows/s, resident memory and planner batches with and without the embedding cache"};
  app.option_defaults()->always_capture_default();
  app.add_option("--demos", demos, "synthetic 84x84 demos written")->check(CLI::Range(1, 1 << 20));
  app.add_option("--length", length, "frames per demo (at least K + L = 31)")->check(CLI::Range(31, 1 << 20));
  app.add_option("--data", data,
                 "a Robomimic file of 84x84 corner_image demos (e.g. `plex gen-data` renders) instead of synthetic "
                 "demos; copied into --dir")
      ->check(CLI::ExistingFile);
  app.add_option("--batch", batch, "windows per batch")->check(CLI::Range(1, 1 << 20));
  app.add_option("--batches", batches, "batches timed per loader setting")->check(CLI::Range(1, 1 << 20));
  app.add_option("--config", config, "model YAML whose image encoder builds the embedding cache");
  app.add_option("--dir", parent, "where the dataset is written (a disk, not tmpfs: reads from disk are measured)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  torch::set_num_threads(1);
  plex::KeepFreedMemory();  // as `plex train` does: batch buffers are reused, not page-faulted in again
  const std::string dir = (std::filesystem::path(parent) / ("plex_bench_ds_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const std::string file = dir + "/bench.hdf5";
  if (!data.empty()) {
    std::filesystem::copy_file(data, file);
    std::printf("copied %s (%.1f MiB)\n", data.c_str(), std::filesystem::file_size(file) / double(1 << 20));
  } else {
    const auto t0 = Clock::now();
    ds::WriterOptions o;
    o.env_args = R"({"env_name": "bench", "type": 100, "env_kwargs": {}})";
    ds::RobomimicWriter w(file, o);
    for (int d = 0; d < demos; ++d) w.Add(SyntheticEpisode(d, length));
    w.Finish({});
    std::printf("wrote %d demos x %d frames of 84x84x3 (%.1f MiB raw, %.1f MiB gzip) in %.1f s\n", demos, length,
                demos * double(length) * 84 * 84 * 3 / (1 << 20), std::filesystem::file_size(file) / double(1 << 20),
                Seconds(t0));
  }
  ds::SamplerConfig sc;
  sc.context = 30;
  sc.lookahead = 1;
  sc.batch_size = batch;
  sc.valid_fraction = 0;
  ds::DatasetConfig dc;
  dc.path = file;

  const double rss0 = RssMiB();
  auto t0 = Clock::now();
  auto mem = ds::TrajectoryStore::Load(dc);
  const double load_s = Seconds(t0);
  const double rss1 = RssMiB();
  const double raw = mem->total_frames() * 84.0 * 84 * 3 / (1 << 20);  // one 84x84 camera
  std::printf(
      "in-RAM store: load %.1f s, resident +%.1f MiB for %.1f MiB of frames (%.2fx raw); store's own count %.1f MiB\n",
      load_s, rss1 - rss0, raw, (rss1 - rss0) / raw, mem->ResidentBytes() / double(1 << 20));
  auto sampler = std::make_shared<ds::WindowSampler>(sc, std::vector<std::shared_ptr<const ds::TrajectoryStore>>{mem});
  for (int threads : {0, 1, 2}) {
    const double wps = WindowsPerSecond(sampler, threads, batches);
    std::printf(
        "  windows of K+L = 31 frames, batch %d, %d loader thread(s): %.0f windows/s (%.0f frames/s); RSS %.1f MiB\n",
        batch, threads, wps, wps * 31, RssMiB());
  }
  dc.lazy = true;
  const double rss2 = RssMiB();
  auto lazy = ds::TrajectoryStore::Load(dc);
  std::printf("lazy store: resident +%.1f MiB (frames stay in the file)\n", RssMiB() - rss2);
  auto lazy_sampler =
      std::make_shared<ds::WindowSampler>(sc, std::vector<std::shared_ptr<const ds::TrajectoryStore>>{lazy});
  for (int threads : {0, 2}) {
    const double wps = WindowsPerSecond(lazy_sampler, threads, std::max(2, batches / 4));
    std::printf("  lazy (gzip hyperslab reads), %d loader thread(s): %.0f windows/s\n", threads, wps);
  }
  lazy_sampler.reset();
  lazy.reset();

  {
    std::vector<uint8_t> frame(84 * 84 * 3, 3);
    volatile uint64_t sink = 0;  // the checksums are used: not optimised away
    const int n = 20000;
    t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
      frame[i % frame.size()] = static_cast<uint8_t>(i);
      sink = sink + ds::FrameChecksum(frame.data(), frame.size());
    }
    const double gbs = n * double(frame.size()) / Seconds(t0) / 1e9;
    std::printf("frame checksums (every frame read is checked): %.1f GB/s, %.0f us of each 31-frame window\n", gbs,
                31 * frame.size() / gbs / 1e3);
  }
  // lazy from the frame file: one pread per window, no lock; raw frames, then each zstd-compressed
  for (ds::FrameCodec codec : {ds::FrameCodec::kRaw, ds::FrameCodec::kZstd}) {
    ds::FrameFileOptions fo;
    fo.codec = codec;
    fo.force = true;
    t0 = Clock::now();
    const ds::FrameFileResult ff = ds::WriteFrameFile(file, fo);
    const double write_s = Seconds(t0);
    const uint64_t stored = ff.bytes - ds::FrameFile(ff.path).header().header_bytes;
    const double window = 31.0 * stored / mem->total_frames();  // bytes a window reads, on average
    std::printf(
        "frame file %s, %s: %.1f MiB (%.2fx smaller than the frames) written in %.1f s (%.0f MiB/s of frames)\n",
        std::filesystem::path(ff.path).filename().c_str(), ds::FrameCodecName(codec), ff.bytes / 1048576.0,
        double(ff.raw_bytes) / stored, write_s, ff.raw_bytes / 1048576.0 / write_s);
    const double rss3 = RssMiB();
    auto from_frames = ds::TrajectoryStore::Load(dc);
    std::printf("  lazy store on it: resident +%.1f MiB (header, checksums%s; frames stay in the file)\n",
                RssMiB() - rss3, codec == ds::FrameCodec::kZstd ? ", sizes" : "");
    auto frames_sampler =
        std::make_shared<ds::WindowSampler>(sc, std::vector<std::shared_ptr<const ds::TrajectoryStore>>{from_frames});
    // windows/s and peak resident memory over `threads` loader-thread counts, frames coming `from`
    auto time_loaders = [&](std::initializer_list<int> thread_counts, bool disk) {
      for (int threads : thread_counts) {
        const double before = RssMiB();
        ResetPeakRss();
        const double wps = WindowsPerSecond(frames_sampler, threads, 3 * batches);
        std::printf(
            "    %d loader thread(s): %.0f windows/s (%.0f MiB/s of frames%s); peak RSS +%.1f MiB over the %.1f MiB "
            "before\n",
            threads, wps, wps * 31 * 84 * 84 * 3 / 1048576.0,
            disk ? (", " + std::to_string(static_cast<int>(wps * window / 1048576.0)) + " MiB/s from the disk").c_str()
                 : "",
            PeakRssMiB() - before, before);
      }
    };
    ds::FrameFile(ff.path).VerifyAll();  // every page read once: in the page cache now
    std::printf("  from the page cache (%.0f%% of the file cached; %d batches timed per setting):\n",
                100 * CachedShare(ff.path), 3 * batches);
    std::printf("    reads alone (31-frame windows, no batch assembly), 1 / 2 threads: %.0f / %.0f windows/s\n",
                ReadsPerSecond(*from_frames, 4000, 1), ReadsPerSecond(*from_frames, 4000, 2));
    time_loaders({0, 1, 2}, false);
    // out of the page cache: each read is dropped from it right after, readahead off, so every
    // window comes from the disk, as it would for a dataset larger than RAM
    DropFromPageCache(ff.path);
    ds::SetDropPagesAfterRead(true);
    std::printf(
        "  out of the page cache (every read followed by POSIX_FADV_DONTNEED on its range, readahead off: each "
        "window comes from the disk, as for a dataset larger than RAM; %.0f%% of the file cached at the start; "
        "%.0f KiB read per window):\n",
        100 * CachedShare(ff.path), window / 1024);
    std::printf("    reads alone (31-frame windows, no batch assembly), 1 / 2 threads: %.0f / %.0f windows/s\n",
                ReadsPerSecond(*from_frames, 1000, 1), ReadsPerSecond(*from_frames, 1000, 2));
    time_loaders({0, 1, 2, 4}, true);  // 4: more reads in flight than cores
    std::printf("    after: %.1f%% of the file in the page cache\n", 100 * CachedShare(ff.path));
    std::printf(
        "    the disk itself (O_DIRECT reads of %.0f KiB, no cache, no checks), 1 / 2 threads: %.0f / %.0f windows/s\n",
        window / 1024, DirectReadsPerSecond(ff.path, static_cast<uint64_t>(window), 1000, 1),
        DirectReadsPerSecond(ff.path, static_cast<uint64_t>(window), 1000, 2));
    ds::SetDropPagesAfterRead(false);
  }

  // planner batches: images through the frozen encoder vs cached features
  auto mc = plex::models::LoadModelConfig(config);
  plex::models::ObsEncoder enc(mc.obs, 0);
  enc->eval();
  bool built = false;
  t0 = Clock::now();
  auto table = ds::LoadOrBuildEmbeddings(enc, *mem, dir + "/cache", 256, &built);
  const double build_s = Seconds(t0);
  t0 = Clock::now();
  ds::LoadOrBuildEmbeddings(enc, *mem, dir + "/cache", 256, &built);
  std::printf("embedding cache (%s trunk, F = %lld): built in %.1f s (%.0f frames/s), reloaded in %.2f s (hit: %s)\n",
              mc.obs.image.trunk.c_str(), static_cast<long long>(table->dim), build_s, mem->total_frames() / build_s,
              Seconds(t0), built ? "no" : "yes");
  const int reps = std::max(3, batches / 4);
  double with_images = 0, with_cache = 0;
  {
    torch::NoGradGuard ng;
    for (int i = 0; i <= reps; ++i) {
      const auto t = Clock::now();
      auto b = sampler->Sample(ds::Split::kTrain, 1000 + i);
      const int64_t B = b.batch.batch_size(), T = b.batch.length();
      plex::models::TensorMap folded;
      for (const auto& [k, v] : b.batch.obs) folded[k] = v.reshape({B * T, 3, 84, 84});
      auto f = enc->forward(folded);
      auto g = enc->forward(b.batch.goal);
      (void)f;
      (void)g;
      if (i > 0) with_images += Seconds(t) / reps;
    }
  }
  ds::WindowSampler cached(sc, {mem});
  cached.UseEmbeddings({table});
  for (int i = 0; i <= reps; ++i) {
    const auto t = Clock::now();
    auto b = cached.Sample(ds::Split::kTrain, 1000 + i);
    if (i > 0) with_cache += Seconds(t) / reps;
  }
  std::printf("planner batch (B %d, T 31): images + frozen encoder %.1f ms, cached features %.2f ms (%.0fx faster)\n",
              batch, 1000 * with_images, 1000 * with_cache, with_images / with_cache);
  std::filesystem::remove_all(dir);
  return 0;
}
