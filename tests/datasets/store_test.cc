// The trajectory store's lazy reads from frame files (datasets/io/frame_file.h): the same bytes
// as the HDF5 hyperslab path and the in-memory store for every window, damaged or stale frame
// files named at load, and conversions stopped at every write (by an error, and by SIGKILL in
// a child process) leaving no frame file and a store that still reads the HDF5 file.
#include "datasets/sampling/store.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "datasets/io/frame_file.h"
#include "datasets/io/robomimic.h"
#include "datasets/sampling/sampler.h"
#include "plex/core/error.h"
#include "tests/datasets/test_util.h"
#include "tests/error_of.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;
using plex::testing::ErrorOf;
using plex::testing::TempDir;
using plex::testing::TinyEpisode;

constexpr int64_t kFrameBytes = 6 * 8 * 3;

void WriteDemos(const std::string& path, const std::vector<int>& lengths, int salt = 0) {
  WriterOptions o;
  o.env_args = R"({"env_name": "reach", "type": 100, "env_kwargs": {}})";
  RobomimicWriter w(path, o);
  std::vector<std::string> names;
  for (size_t i = 0; i < lengths.size(); ++i) {
    names.push_back("demo_" + std::to_string(i));
    Episode e = TinyEpisode("demo_" + std::to_string(i), lengths[i], 6, 8, 3, static_cast<int>(i) + salt);
    ImageSeq wrist = e.images.at("corner_image");
    for (auto& v : wrist.data) v = static_cast<uint8_t>(255 - v);
    e.images["wrist_image"] = wrist;
    w.Add(e);
  }
  w.Finish(SplitMasks(names, 0.34, 0));
}

std::shared_ptr<TrajectoryStore> Load(const std::string& path, bool lazy) {
  DatasetConfig c;
  c.path = path;
  c.image_keys = {"wrist_image", "corner_image"};  // not the file's order
  c.lazy = lazy;
  return TrajectoryStore::Load(c);
}

// Every window [start, start + count) of every trajectory and camera, as `s` copies it.
std::vector<uint8_t> AllWindows(const TrajectoryStore& s) {
  std::vector<uint8_t> all, buf;
  for (size_t t = 0; t < s.size(); ++t)
    for (size_t c = 0; c < s.cameras().size(); ++c)
      for (int64_t start = 0; start < s.traj(t).length; ++start)
        for (int64_t count = 1; start + count <= s.traj(t).length; ++count) {
          buf.assign(count * kFrameBytes, 0);
          s.CopyFrames(t, c, start, count, buf.data());
          all.insert(all.end(), buf.begin(), buf.end());
        }
  return all;
}

std::vector<std::string> Listing(const TempDir& d) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d.path())) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Flips one bit of `path` at `offset`, in place.
void FlipBit(const std::string& path, uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.get(c);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(static_cast<char>(c ^ 1));
}

TEST(Store, LazyFramesFromTheFrameFileEqualHdf5AndMemory) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {9, 4, 13});
  const auto mem = Load(h5, false);
  const auto hdf5 = Load(h5, true);  // no frame file yet: hyperslab reads
  WriteFrameFile(h5, {});
  const auto frames = Load(h5, true);
  const std::vector<uint8_t> want = AllWindows(*mem);
  ASSERT_EQ(want.size(), 2u * (9 * 10 * 11 + 4 * 5 * 6 + 13 * 14 * 15) / 6 * kFrameBytes);
  EXPECT_TRUE(AllWindows(*hdf5) == want);
  EXPECT_TRUE(AllWindows(*frames) == want);
  EXPECT_EQ(frames->ResidentBytes(), hdf5->ResidentBytes());  // frames stay on disk
  // the same batches through the sampler, on loader threads
  SamplerConfig c;
  c.context = 5;
  c.lookahead = 1;
  c.batch_size = 16;
  c.valid_fraction = 0;
  auto a = std::make_shared<WindowSampler>(c, std::vector<std::shared_ptr<const TrajectoryStore>>{mem});
  auto b = std::make_shared<WindowSampler>(c, std::vector<std::shared_ptr<const TrajectoryStore>>{frames});
  BatchLoader la(a, Split::kTrain, 0, 2), lb(b, Split::kTrain, 2, 2);
  for (int i = 0; i < 4; ++i) {
    const SampledBatch x = la.Next(), y = lb.Next();
    for (const char* cam : {"corner", "wrist"}) {
      EXPECT_TRUE(torch::equal(x.batch.obs.at(cam), y.batch.obs.at(cam))) << cam;
      EXPECT_TRUE(torch::equal(x.batch.goal.at(cam), y.batch.goal.at(cam))) << cam;
    }
  }
  // reads come from the frame file: a damaged frame there is found by the store's read
  uint64_t frame2 = 0;  // the middle of demo_0's corner_image frame 2 (the file closes here)
  {
    const FrameFile f(h5 + ".frames");
    const FrameHeader& h = f.header();
    ASSERT_EQ(h.codec, FrameCodec::kZstd);  // the default
    frame2 = h.header_bytes + h.sizes[0] + h.sizes[1] + h.sizes[2] / 2;
  }
  FlipBit(h5 + ".frames", frame2);
  std::vector<uint8_t> buf(4 * kFrameBytes);
  EXPECT_NO_THROW(frames->CopyFrames(0, 1, 3, 4, buf.data()));
  const std::string m = ErrorOf([&] { frames->CopyFrames(0, 1, 1, 4, buf.data()); });
  EXPECT_NE(m.find("reach.hdf5.frames: demo_0: corner_image: frame 2 does "), std::string::npos) << m;
  // raw frames read the same
  FrameFileOptions raw;
  raw.codec = FrameCodec::kRaw;
  EXPECT_TRUE(WriteFrameFile(h5, raw).written);
  EXPECT_TRUE(AllWindows(*Load(h5, true)) == want);
}

TEST(Store, ADamagedStaleOrIncompleteFrameFileIsAnErrorAtLoad) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6, 7});
  const std::string path = WriteFrameFile(h5, {}).path;
  const std::string whole = plex::testing::ReadText(path);
  // truncated
  fs::resize_file(path, whole.size() - 3);
  std::string m = ErrorOf([&] { Load(h5, true); });
  EXPECT_NE(m.find(path + ": truncated: "), std::string::npos) << m;
  EXPECT_NO_THROW(Load(h5, false));  // an eager store does not read it
  // a flipped bit in the header
  std::ofstream(path, std::ios::binary | std::ios::trunc) << whole;
  FlipBit(path, 300);
  m = ErrorOf([&] { Load(h5, true); });
  EXPECT_NE(m.find(path + ": header checksum mismatch (the header is corrupt); rebuild it with `plex frames --data " +
                   h5 + "`"),
            std::string::npos)
      << m;
  // stale: the HDF5 file rewritten after the frame file was made
  std::ofstream(path, std::ios::binary | std::ios::trunc) << whole;
  EXPECT_NO_THROW(Load(h5, true));
  WriteDemos(h5, {5, 6, 7}, /*salt=*/1);
  m = ErrorOf([&] { Load(h5, true); });
  EXPECT_NE(m.find(path + ": stale: it was made from " + h5), std::string::npos) << m;
  EXPECT_NE(m.find("rebuild it with `plex frames --data " + h5 + "` (or delete it to read frames from the HDF5 file)"),
            std::string::npos)
      << m;
  // a key the config reads that the frame file lacks
  FrameFileOptions o;
  o.keys = {"corner_image"};
  o.force = true;
  WriteFrameFile(h5, o);
  m = ErrorOf([&] { Load(h5, true); });
  EXPECT_NE(m.find(path +
                   ": holds the image keys corner_image, not wrist_image, which the dataset config reads; "
                   "rebuild it with `plex frames --data " +
                   h5 + " --cameras wrist_image,corner_image`"),
            std::string::npos)
      << m;
}

TEST(Store, AConversionStoppedAtAnyWriteLeavesNoFrameFileAndHdf5ReadsWork) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6, 7});
  const std::vector<uint8_t> want = AllWindows(*Load(h5, false));
  int64_t writes = 0;
  FrameFileOptions count;
  count.after_write = [&](int64_t n) { writes = n; };
  WriteFrameFile(h5, count);
  fs::remove(h5 + ".frames");
  ASSERT_GT(writes, 3);
  for (int64_t k = 1; k <= writes; ++k) {
    // an error at write k: the temporary is removed
    FrameFileOptions fail;
    fail.after_write = [k](int64_t n) {
      if (n == k) throw UserError("injected");
    };
    EXPECT_EQ(ErrorOf([&] { WriteFrameFile(h5, fail); }), "injected");
    EXPECT_EQ(Listing(d), std::vector<std::string>{"reach.hdf5"}) << "write " << k;
    // killed at write k (no unwinding, as a kill -9 or a power cut): its temporary stays behind
    const pid_t child = ::fork();
    if (child == 0) {
      FrameFileOptions die;
      die.after_write = [k](int64_t n) {
        if (n == k) ::kill(::getpid(), SIGKILL);
      };
      try {
        WriteFrameFile(h5, die);
      } catch (...) {}
      ::_exit(3);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "write " << k << ": status " << status;
    const std::string tmp = "reach.hdf5.frames.tmp-" + std::to_string(child);
    EXPECT_EQ(Listing(d), (std::vector<std::string>{"reach.hdf5", tmp})) << "write " << k;
    // no frame file: the lazy store reads the HDF5 file (and never the temporary)
    EXPECT_TRUE(AllWindows(*Load(h5, true)) == want) << "write " << k;
    // the next conversion removes the dead one's temporary and finishes
    EXPECT_TRUE(WriteFrameFile(h5, {}).written);
    EXPECT_EQ(Listing(d), (std::vector<std::string>{"reach.hdf5", "reach.hdf5.frames"}));
    EXPECT_TRUE(AllWindows(*Load(h5, true)) == want) << "write " << k;
    fs::remove(h5 + ".frames");
  }
}

const char* kMwWrite = R"PY(
import sys, json, h5py, numpy as np
f = h5py.File(sys.argv[1], "w")
f.attrs["metadata"] = json.dumps({"task": "door-lock"})
for i, n in enumerate([6, 9]):
    g = f.create_group("traj_%d" % i)
    rgb = np.random.RandomState(i).randint(0, 256, size=(n, 4, 5, 3)).astype(np.uint8)
    g.create_dataset("observations", data=rgb[..., ::-1], compression="gzip")  # stored BGR
    g.create_dataset("proprio_states", data=np.zeros((n, 8), dtype=np.float32))
    g.create_dataset("actions", data=np.full((n, 4), 0.5, dtype=np.float32))
f.close()
)PY";

TEST(Store, TheMetaWorldLayoutsFrameFileHoldsRgb) {
  if (plex::testing::PythonWithH5py().empty()) GTEST_SKIP() << "/usr/bin/python3 with h5py not found";
  TempDir d;
  const std::string h5 = d / "door-lock.hdf5";
  ASSERT_EQ(plex::testing::RunPython(d, kMwWrite, h5), 0) << plex::testing::ReadText(d / "py.log");
  DatasetConfig c;
  c.path = h5;
  auto mem = TrajectoryStore::Load(c);
  auto all = [](const TrajectoryStore& s) {
    std::vector<uint8_t> out, buf;
    for (size_t t = 0; t < s.size(); ++t)
      for (int64_t start = 0; start < s.traj(t).length; ++start) {
        buf.assign((s.traj(t).length - start) * 4 * 5 * 3, 0);
        s.CopyFrames(t, 0, start, s.traj(t).length - start, buf.data());
        out.insert(out.end(), buf.begin(), buf.end());
      }
    return out;
  };
  const auto want = all(*mem);
  FrameFileOptions o;
  o.keys = {"corner"};  // the layout's one camera
  EXPECT_TRUE(WriteFrameFile(h5, o).written);
  EXPECT_EQ(FrameFile(h5 + ".frames").header().keys, std::vector<std::string>{"observations"});
  c.lazy = true;
  EXPECT_TRUE(all(*TrajectoryStore::Load(c)) == want);
}

}  // namespace
}  // namespace plex::datasets
