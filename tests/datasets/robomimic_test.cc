// Robomimic HDF5: write -> read round trips, files written by h5py the way other tools write
// them, Robomimic's own loading steps on our files, and malformed files (each a UserError
// naming the file, the demo and the key; never a crash).
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "datasets/io/hdf5.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "tests/datasets/h5_dump.h"
#include "tests/datasets/test_util.h"

namespace plex::datasets {
namespace {

using plex::testing::TempDir;
using plex::testing::TinyEpisode;

const char* kEnvArgs =
    R"({"env_name": "reach", "env_version": "test", "type": 100, "env_kwargs": {"suite": "sawyer"}})";

std::string WriteTiny(const TempDir& dir, const std::string& name = "tiny.hdf5") {
  WriterOptions o;
  o.env_args = kEnvArgs;
  o.chunk_rows = 2;
  RobomimicWriter w(dir / name, o);
  // gaps and an order HDF5 iterates differently (demo_10 sorts before demo_2 lexicographically)
  w.Add(TinyEpisode("demo_10", 5, 6, 8, 2, 10));
  w.Add(TinyEpisode("demo_0", 4, 6, 8, -1, 0));
  w.Add(TinyEpisode("demo_2", 7, 6, 8, 3, 2));
  w.Finish({{"train", {"demo_0", "demo_10"}}, {"valid", {"demo_2"}}});
  return dir / name;
}

// Expects `fn` to throw a UserError whose message contains every string of `parts`.
template <class Fn>
void ExpectUserError(Fn fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    FAIL() << "no error thrown";
  } catch (const plex::UserError& e) {
    const std::string m = e.what();
    for (const auto& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "message '" << m << "' lacks '" << p << "'";
  }
}

ReadOptions TinyOptions() {
  ReadOptions o;
  o.image_keys = {"corner_image"};
  o.lowdim_keys = {"proprio"};
  o.read_states = true;
  return o;
}

TEST(Robomimic, RoundTripKeepsEveryArrayAndNumericOrder) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  RobomimicReader r(path);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.info().demos[0].name, "demo_0");
  EXPECT_EQ(r.info().demos[1].name, "demo_2");
  EXPECT_EQ(r.info().demos[2].name, "demo_10");
  EXPECT_TRUE(r.info().has_total);
  EXPECT_EQ(r.info().total, 16);
  EXPECT_EQ(r.info().env_args, kEnvArgs);
  EXPECT_EQ(r.MaskIndices("train"), (std::vector<size_t>{0, 2}));
  EXPECT_EQ(r.MaskIndices("valid"), (std::vector<size_t>{1}));
  EXPECT_THROW(r.MaskIndices("20_percent"), plex::UserError);
  const std::pair<const char*, int> expected[] = {{"demo_0", 0}, {"demo_2", 2}, {"demo_10", 10}};
  const int64_t lengths[] = {4, 7, 5};
  const int firsts[] = {-1, 3, 2};
  for (size_t i = 0; i < 3; ++i) {
    const Episode want = TinyEpisode(expected[i].first, lengths[i], 6, 8, firsts[i], expected[i].second);
    const Episode got = r.Read(i, TinyOptions());
    EXPECT_EQ(got.name, want.name);
    EXPECT_EQ(got.length, want.length);
    EXPECT_EQ(got.images.at("corner_image").data, want.images.at("corner_image").data);
    EXPECT_EQ(got.images.at("corner_image").height, 6);
    EXPECT_EQ(got.images.at("corner_image").width, 8);
    EXPECT_EQ(got.lowdim.at("proprio").dim, 3);
    EXPECT_EQ(got.lowdim.at("proprio").data, want.lowdim.at("proprio").data);
    EXPECT_EQ(got.actions.data, want.actions.data);
    EXPECT_EQ(got.states.data, want.states.data);  // float64: bit-exact
    EXPECT_EQ(got.rewards, want.rewards);
    EXPECT_EQ(got.dones, want.dones);
    EXPECT_EQ(got.successes, want.successes);
    EXPECT_EQ(got.success, want.success);
    EXPECT_EQ(got.model_file, "<mujoco/>");
  }
  // hyperslab reads of a frame range
  std::vector<uint8_t> frames(2 * 6 * 8 * 3);
  r.ReadFrames(1, "corner_image", 3, 2, frames.data());
  const Episode want = TinyEpisode("demo_2", 7, 6, 8, 3, 2);
  EXPECT_TRUE(std::equal(frames.begin(), frames.end(), want.images.at("corner_image").data.begin() + 3 * 6 * 8 * 3));
  const std::string text = FormatInspect(r.info());
  for (const char* s :
       {"demos: 3", "obs/corner_image  (4, 6, 8, 3)  uint8", "mask train: 2 demos", "env_name", "demo_10=5"})
    EXPECT_NE(text.find(s), std::string::npos) << s << "\n" << text;
}

TEST(Robomimic, UnfinishedWriterLeavesNoFile) {
  TempDir dir;
  std::string tmp;
  {
    RobomimicWriter w(dir / "x.hdf5", WriterOptions{});
    w.Add(TinyEpisode("demo_0", 3));
    tmp = w.temp_path();
    EXPECT_TRUE(std::filesystem::exists(tmp));
  }
  EXPECT_FALSE(std::filesystem::exists(tmp));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.hdf5"));
}

TEST(Robomimic, WriterRejectsInconsistentEpisodes) {
  TempDir dir;
  RobomimicWriter w(dir / "x.hdf5", WriterOptions{});
  Episode e = TinyEpisode("demo_0", 3);
  e.actions.data.pop_back();
  e.actions.data.pop_back();
  ExpectUserError([&] { w.Add(e); }, {"demo_0", "actions", "2 rows"});
  ExpectUserError([&] { w.Add(TinyEpisode("episode_1", 3)); }, {"demo_N"});
}

TEST(Robomimic, SplitMasksAreSeededAndDisjoint) {
  std::vector<std::string> names;
  for (int i = 0; i < 20; ++i) names.push_back("demo_" + std::to_string(i));
  const auto a = SplitMasks(names, 0.2, 7), b = SplitMasks(names, 0.2, 7), c = SplitMasks(names, 0.2, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a.at("valid"), c.at("valid"));
  EXPECT_EQ(a.at("valid").size(), 4u);
  EXPECT_EQ(a.at("train").size(), 16u);
  for (const auto& v : a.at("valid")) EXPECT_EQ(std::count(a.at("train").begin(), a.at("train").end(), v), 0);
  EXPECT_EQ(SplitMasks({"demo_0", "demo_1"}, 0.1, 0).at("valid").size(), 1u);
  EXPECT_EQ(SplitMasks({"demo_0"}, 0.5, 0).at("valid").size(), 0u);
}

// ---- precompressed chunks ------------------------------------------------------------------

// `n` bytes of a splitmix64 stream: incompressible, so deflate expands them a little.
std::vector<uint8_t> NoiseBytes(size_t n, uint64_t seed) {
  std::vector<uint8_t> out(n);
  for (size_t i = 0; i < n; ++i) {
    seed += 0x9E3779B97F4A7C15ull;
    uint64_t z = (seed ^ (seed >> 30)) * 0xBF58476D1CE4E5B9ull;
    out[i] = static_cast<uint8_t>((z ^ (z >> 27)) >> 56);
  }
  return out;
}

// h5::WriteDataset compresses the chunks itself and stores them with H5Dwrite_chunk; the file
// must hold what HDF5's filter pipeline stored when the writer called H5Dwrite (the code below
// named "pipeline" is that earlier writer): the same chunk dims and filter parameters, the same
// compressed bytes in every chunk, edge chunks included, and the same values.
TEST(Hdf5Chunks, PrecompressedChunksAreWhatTheFilterPipelineStores) {
  TempDir dir;
  struct Case {
    h5::Type type;
    hid_t mem;
    std::vector<int64_t> shape;
    int gzip;
    int64_t chunk_rows;
    bool noise;
  };
  const Case cases[] = {
      {h5::Type::kUInt8, H5T_NATIVE_UINT8, {21, 6, 8, 3}, 4, 8, false},  // edge chunk of 5 frames
      {h5::Type::kUInt8, H5T_NATIVE_UINT8, {21, 6, 8, 3}, 4, 8, true},   // deflate expands noise
      {h5::Type::kUInt8, H5T_NATIVE_UINT8, {3, 6, 8, 3}, 1, 8, false},   // one chunk, fewer rows than chunk_rows
      {h5::Type::kUInt8, H5T_NATIVE_UINT8, {16, 4, 4, 3}, 9, 8, false},  // chunks fill the rows exactly
      {h5::Type::kFloat64, H5T_NATIVE_DOUBLE, {300, 7}, 4, 256, true},
      {h5::Type::kFloat64, H5T_NATIVE_DOUBLE, {300, 7}, 4, 256, false},
      {h5::Type::kInt64, H5T_NATIVE_INT64, {25}, 4, 4096, false},
      {h5::Type::kFloat32, H5T_NATIVE_FLOAT, {5, 2}, 6, 2, false},
      {h5::Type::kFloat64, H5T_NATIVE_DOUBLE, {10, 3}, 0, 8, false},  // no filter: contiguous
      {h5::Type::kFloat64, H5T_NATIVE_DOUBLE, {0, 3}, 4, 8, false},   // empty: contiguous
  };
  const std::string path = dir / "chunks.h5";
  {
    h5::Handle f = h5::CreateFile(path);
    for (size_t i = 0; i < std::size(cases); ++i) {
      const Case& c = cases[i];
      const size_t elem = H5Tget_size(c.mem);
      size_t n = 1;
      for (auto d : c.shape) n *= d;
      std::vector<uint8_t> data = NoiseBytes(n * elem, i);
      if (!c.noise)  // smooth values, as frames and trajectories are
        for (size_t k = 0; k < n; ++k) {
          const double v = std::sin(0.01 * k) * 100;
          if (c.type == h5::Type::kUInt8) data[k] = static_cast<uint8_t>(k / 7 % 256);
          if (c.type == h5::Type::kFloat64) std::memcpy(data.data() + 8 * k, &v, 8);
          if (c.type == h5::Type::kFloat32) reinterpret_cast<float*>(data.data())[k] = static_cast<float>(v);
          if (c.type == h5::Type::kInt64) reinterpret_cast<int64_t*>(data.data())[k] = k % 3 == 0;
        }
      h5::WriteDataset(f.id(), "ours_" + std::to_string(i), c.type, c.shape, data.data(), c.gzip, c.chunk_rows);
      // the pipeline: what WriteDataset did before it compressed chunks itself
      std::vector<hsize_t> dims(c.shape.begin(), c.shape.end());
      h5::Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
      h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
      if (c.gzip > 0 && dims[0] > 0) {
        std::vector<hsize_t> chunk = dims;
        chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], c.chunk_rows));
        H5Pset_chunk(dcpl.id(), static_cast<int>(chunk.size()), chunk.data());
        H5Pset_deflate(dcpl.id(), c.gzip);
      }
      hid_t file_type = c.type == h5::Type::kUInt8     ? H5T_STD_U8LE
                        : c.type == h5::Type::kInt64   ? H5T_STD_I64LE
                        : c.type == h5::Type::kFloat32 ? H5T_IEEE_F32LE
                                                       : H5T_IEEE_F64LE;
      h5::Handle d(H5Dcreate2(f.id(), ("pipeline_" + std::to_string(i)).c_str(), file_type, space.id(), H5P_DEFAULT,
                              dcpl.id(), H5P_DEFAULT));
      ASSERT_TRUE(d.valid());
      if (n > 0) {
        ASSERT_GE(H5Dwrite(d.id(), c.mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
      }
    }
  }
  const plex::testing::FileDump dump = plex::testing::DumpFile(path);
  for (size_t i = 0; i < std::size(cases); ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    const auto& ours = dump.datasets.at("ours_" + std::to_string(i));
    const auto& pipeline = dump.datasets.at("pipeline_" + std::to_string(i));
    EXPECT_EQ(ours.chunk, pipeline.chunk);
    EXPECT_EQ(ours.filters, pipeline.filters);
    EXPECT_EQ(ours.values, pipeline.values);
    EXPECT_EQ(ours.storage_bytes, pipeline.storage_bytes);
    ASSERT_EQ(ours.chunks.size(), pipeline.chunks.size());
    for (const auto& [row, chunk] : pipeline.chunks) {
      EXPECT_EQ(ours.chunks.at(row).first, chunk.first) << "filter mask of the chunk at row " << row;
      EXPECT_TRUE(ours.chunks.at(row).second == chunk.second) << "bytes of the chunk at row " << row;
    }
    const bool chunked = cases[i].gzip > 0 && cases[i].shape[0] > 0;
    EXPECT_EQ(ours.chunk.empty(), !chunked);
    EXPECT_EQ(ours.chunks.size(), chunked ? (cases[i].shape[0] + ours.chunk[0] - 1) / ours.chunk[0] : 0);
  }
  // deflate expanded the noise: stored as compressed all the same (filter mask 0), as HDF5 does
  EXPECT_GT(dump.datasets.at("ours_1").storage_bytes, 21u * 6 * 8 * 3);
}

// A compression that cannot be done names the file, the demo and the dataset, and the writer
// still leaves no file behind.
TEST(Robomimic, AFailedCompressionNamesTheFileAndTheDataset) {
  TempDir dir;
  std::string tmp;
  {
    WriterOptions o;
    o.gzip = 12;  // zlib's levels are 0-9
    RobomimicWriter w(dir / "x.hdf5", o);
    tmp = w.temp_path();
    ExpectUserError([&] { w.Add(TinyEpisode("demo_0", 3)); }, {tmp + ": demo_0: actions", "gzip level 12"});
  }
  EXPECT_FALSE(std::filesystem::exists(tmp));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.hdf5"));
}

// Writes an incompressible episode under a 64 KiB file-size limit (as a full disk would stop
// it): true when Add's error names the file, the demo and the dataset, and neither the
// temporary nor a final file is left once the writer is gone. Runs in a child process.
bool AWriteFailsAndIsNamed(const std::string& dir) {
  std::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG instead of killing us
  const rlimit limit{64 << 10, 64 << 10};
  setrlimit(RLIMIT_FSIZE, &limit);
  Episode e = TinyEpisode("demo_0", 40, 64, 64);
  e.images.at("corner_image").data = NoiseBytes(40 * 64 * 64 * 3, 1);  // 480 KiB
  std::string tmp;
  bool named = false;
  {
    RobomimicWriter w(dir + "/x.hdf5", WriterOptions{});
    tmp = w.temp_path();
    try {
      w.Add(e);
    } catch (const plex::UserError& err) {
      std::fprintf(stderr, "%s\n", err.what());
      named = std::string(err.what()).find(tmp + ": demo_0: obs/corner_image: ") == 0;
    }
  }
  return named && !std::filesystem::exists(tmp) && !std::filesystem::exists(dir + "/x.hdf5");
}

TEST(RobomimicDeathTest, AFailedChunkWriteNamesTheFileAndTheDataset) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // the test binary may run threads (torch's pool)
  TempDir dir;
  EXPECT_EXIT(std::_Exit(AWriteFailsAndIsNamed(dir.path()) ? 0 : 1), ::testing::ExitedWithCode(0),
              "x\\.hdf5\\.tmp-[0-9]+: demo_0: obs/corner_image: cannot write chunk 0 of 5");
}

// ---- malformed files -----------------------------------------------------------------------

// Opens `path` read-write and runs `edit(file)`.
template <class Fn>
void Edit(const std::string& path, Fn edit) {
  h5::Handle f = h5::OpenFile(path, true);
  edit(f.id());
}

TEST(RobomimicMalformed, TruncatedFile) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "truncated"});
  std::filesystem::resize_file(path, 100);
  ExpectUserError([&] { RobomimicReader r(path); }, {path});
  std::filesystem::resize_file(path, 0);
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "empty"});
}

TEST(RobomimicMalformed, NotHdf5OrMissing) {
  TempDir dir;
  std::ofstream(dir / "x.hdf5") << "<html>404 not found</html>";
  ExpectUserError([&] { RobomimicReader r(dir / "x.hdf5"); }, {dir / "x.hdf5", "file signature not found"});
  ExpectUserError([&] { RobomimicReader r(dir / "none.hdf5"); }, {dir / "none.hdf5", "no such file"});
}

TEST(RobomimicMalformed, MissingKeyNamesFileDemoAndKey) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  {
    RobomimicReader r(path);  // closed before the edits below (HDF5 refuses mixed access modes)
    ReadOptions o = TinyOptions();
    o.image_keys = {"agentview_image"};
    ExpectUserError([&] { r.Read(1, o); }, {path, "demo_2", "obs/agentview_image", "corner_image"});
  }
  Edit(path, [](hid_t f) { H5Ldelete(f, "data/demo_10/actions", H5P_DEFAULT); });
  {
    RobomimicReader r2(path);
    ExpectUserError([&] { r2.Read(2, TinyOptions()); }, {path, "demo_10", "'actions'"});
    ReadOptions video = TinyOptions();
    video.require_actions = false;
    EXPECT_EQ(r2.Read(2, video).actions.dim, 0);
  }
  Edit(path, [](hid_t f) { H5Ldelete(f, "data", H5P_DEFAULT); });
  ExpectUserError([&] { RobomimicReader r3(path); }, {path, "'data'"});
}

TEST(RobomimicMalformed, WrongDtypeOrShape) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    H5Ldelete(f, "data/demo_0/obs/corner_image", H5P_DEFAULT);
    std::vector<float> v(4 * 6 * 8 * 3, 0.5f);
    h5::WriteDataset(f, "data/demo_0/obs/corner_image", h5::Type::kFloat32, {4, 6, 8, 3}, v.data(), 0, 1);
    H5Ldelete(f, "data/demo_2/obs/corner_image", H5P_DEFAULT);
    std::vector<uint8_t> u(7 * 6 * 8);
    h5::WriteDataset(f, "data/demo_2/obs/corner_image", h5::Type::kUInt8, {7, 6, 8}, u.data(), 0, 1);
    H5Ldelete(f, "data/demo_10/obs/proprio", H5P_DEFAULT);
    std::vector<double> p(5 * 2 * 2);
    h5::WriteDataset(f, "data/demo_10/obs/proprio", h5::Type::kFloat64, {5, 2, 2}, p.data(), 0, 1);
  });
  RobomimicReader r(path);
  ExpectUserError([&] { r.Read(0, TinyOptions()); }, {path, "demo_0", "obs/corner_image", "dtype float32", "uint8"});
  ExpectUserError([&] { r.Read(1, TinyOptions()); }, {path, "demo_2", "obs/corner_image", "(7, 6, 8)"});
  ExpectUserError([&] { r.Read(2, TinyOptions()); }, {path, "demo_10", "obs/proprio", "(5, 2, 2)"});
}

TEST(RobomimicMalformed, NumSamplesAndTotalMismatch) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    h5::Handle g = h5::OpenGroup(f, "data/demo_2", "");
    h5::WriteIntAttr(g.id(), "num_samples", 9);
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "demo_2", "has 7 rows but num_samples = 9"});
  Edit(path, [](hid_t f) {
    h5::Handle g = h5::OpenGroup(f, "data/demo_2", "");
    h5::WriteIntAttr(g.id(), "num_samples", 7);
    h5::Handle d = h5::OpenGroup(f, "data", "");
    h5::WriteIntAttr(d.id(), "total", 15);
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "total = 15", "sum to 16"});
  Edit(path, [](hid_t f) {
    h5::Handle d = h5::OpenGroup(f, "data", "");
    h5::WriteIntAttr(d.id(), "total", 16);
    h5::Handle g = h5::OpenGroup(f, "data/demo_0", "");
    H5Adelete(g.id(), "num_samples");
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "demo_0", "num_samples"});
}

TEST(RobomimicMalformed, MaskNamingAMissingDemo) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    H5Ldelete(f, "mask/valid", H5P_DEFAULT);
    h5::Handle m = h5::OpenGroup(f, "mask", "");
    h5::WriteFixedStrings(m.id(), "valid", {"demo_3"});
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "mask/valid", "demo_3"});
}

// `plex train` on a file with one zero-length demo crashed (frame -1 in the sampler)
TEST(RobomimicMalformed, AnEmptyDemoIsNamed) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    h5::Handle d = h5::OpenGroup(f, "data", "");
    h5::Handle g = h5::CreateGroup(d.id(), "demo_20");
    h5::WriteIntAttr(g.id(), "num_samples", 0);
    H5Adelete(d.id(), "total");
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "demo_20", "num_samples = 0", "at least one step"});
}

TEST(RobomimicMalformed, NonFiniteValuesAreNamedWithStepAndColumn) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    H5Ldelete(f, "data/demo_2/actions", H5P_DEFAULT);
    std::vector<double> a(7 * 2, 0.1);
    a[3 * 2 + 1] = std::nan("");
    h5::WriteDataset(f, "data/demo_2/actions", h5::Type::kFloat64, {7, 2}, a.data(), 0, 1);
  });
  RobomimicReader r(path);
  ExpectUserError([&] { r.Read(1, TinyOptions()); }, {path, "demo_2", "actions", "step 3, column 1 is nan"});
  const auto problems = r.CheckAllDemos();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("demo_2: actions: step 3, column 1"), std::string::npos) << problems[0];
}

// `data inspect` looked at demo_0 only: a later demo's missing or mis-shaped key went unseen
TEST(RobomimicMalformed, CheckAllDemosComparesEveryDemoWithTheFirst) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  EXPECT_TRUE(RobomimicReader(path).CheckAllDemos().empty());
  Edit(path, [](hid_t f) {
    H5Ldelete(f, "data/demo_10/actions", H5P_DEFAULT);
    H5Ldelete(f, "data/demo_2/obs/proprio", H5P_DEFAULT);
    std::vector<double> p(7 * 5);
    h5::WriteDataset(f, "data/demo_2/obs/proprio", h5::Type::kFloat64, {7, 5}, p.data(), 0, 1);
  });
  const auto problems = RobomimicReader(path).CheckAllDemos();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("demo_2: obs/proprio: float64 (7, 5), but demo_0 has float64 (4, 3)"), std::string::npos)
      << problems[0];
  EXPECT_NE(problems[1].find("demo_10: missing key 'actions' (demo_0 has it)"), std::string::npos) << problems[1];
}

TEST(RobomimicMalformed, ADanglingLinkIsNamed) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [&](hid_t f) {
    H5Ldelete(f, "data/demo_2/actions", H5P_DEFAULT);
    H5Lcreate_external((dir / "gone.hdf5").c_str(), "/actions", f, "data/demo_2/actions", H5P_DEFAULT, H5P_DEFAULT);
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "demo_2: actions", "dangling external link"});
}

// dimensions no file of this size can hold: an error, not an allocation of the claimed size
TEST(RobomimicMalformed, ClaimedDimensionsBeyondTheStoredBytesAreRefused) {
  TempDir dir;
  const std::string path = WriteTiny(dir);
  Edit(path, [](hid_t f) {
    H5Ldelete(f, "data/demo_2/states", H5P_DEFAULT);
    h5::Handle g = h5::OpenGroup(f, "data/demo_2", "");
    const hsize_t dims[2] = {7, hsize_t{1} << 40}, chunk[2] = {1, 1024};
    h5::Handle space(H5Screate_simple(2, dims, nullptr));
    h5::Handle plist(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(plist.id(), 2, chunk);
    h5::Handle ds(H5Dcreate2(g.id(), "states", H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, plist.id(), H5P_DEFAULT));
  });
  ExpectUserError([&] { RobomimicReader r(path); }, {path, "demo_2: states", "claims", "refusing to allocate"});
}

// ---- interop with h5py ----------------------------------------------------------------------

// Robomimic's loading steps (robomimic/utils/dataset.py, file_utils.py) on our file.
const char* kRobomimicLoad = R"PY(
import sys, json, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
demos = list(f["data"].keys())
inds = np.argsort([int(elem[5:]) for elem in demos])
demos = [demos[i] for i in inds]
assert demos == ["demo_0", "demo_2", "demo_10"], demos
env_meta = json.loads(f["data"].attrs["env_args"])
assert env_meta["env_name"] == "reach" and env_meta["type"] == 100, env_meta
assert isinstance(env_meta["env_kwargs"], dict)
total = 0
salts = {"demo_0": 0, "demo_2": 2, "demo_10": 10}
for ep in demos:
    g = f["data/{}".format(ep)]
    n = int(g.attrs["num_samples"])
    total += n
    assert g["actions"].shape == (n, 2) and g["actions"].dtype == np.float64
    assert g["rewards"].shape == (n,) and g["dones"].shape == (n,)
    assert g["dones"][()][-1] == 1
    assert g["states"].shape == (n, 4)
    img = g["obs/corner_image"]
    assert img.dtype == np.uint8 and img.shape == (n, 6, 8, 3), (img.dtype, img.shape)
    assert img.compression == "gzip" and img.chunks is not None
    t, y, x, c = np.meshgrid(np.arange(n), np.arange(6), np.arange(8), np.arange(3), indexing="ij")
    assert (img[()] == (t * 7 + y * 3 + x + c * 50 + salts[ep]) % 251).all()
    assert g["obs/proprio"].shape == (n, 3)
    assert isinstance(g.attrs["model_file"], str)
    assert bool(g.attrs["success"]) == (ep != "demo_0")
    assert g["successes"].shape == (n,)
assert int(f["data"].attrs["total"]) == total == 16
train = [elem.decode("utf-8") for elem in np.array(f["mask/train"][:])]
valid = [elem.decode("utf-8") for elem in np.array(f["mask/valid"][:])]
assert train == ["demo_0", "demo_10"] and valid == ["demo_2"], (train, valid)
print("ok")
)PY";

TEST(RobomimicInterop, RobomimicsLoaderReadsOurFile) {
  if (plex::testing::PythonWithH5py().empty()) GTEST_SKIP() << "/usr/bin/python3 with h5py not found";
  TempDir dir;
  const std::string path = WriteTiny(dir);
  EXPECT_EQ(plex::testing::RunPython(dir, kRobomimicLoad, path), 0) << plex::testing::ReadText(dir / "py.log");
}

// A file as robosuite/robomimic conversion scripts write it: fixed-length env_args, int32
// attrs, bool (enum) attrs and datasets, nested groups, gzip chunks, gaps in the numbering,
// fixed- and variable-length mask strings.
const char* kForeignWrite = R"PY(
import sys, json, h5py, numpy as np
f = h5py.File(sys.argv[1], "w")
data = f.create_group("data")
data.attrs["env_args"] = np.string_(json.dumps({"env_name": "Lift", "type": 1, "env_kwargs": {}}))
data.attrs["repository_version"] = "1.4.1"
lengths = {1: 5, 3: 7, 12: 4}
for num, n in lengths.items():
    g = data.create_group("demo_%d" % num)
    g.attrs["num_samples"] = np.int32(n)
    g.attrs["success"] = np.bool_(num != 3)
    g.attrs["model_file"] = "<mujoco model='m%d'/>" % num
    g.create_dataset("actions", data=np.full((n, 7), num, dtype=np.float32))
    img = (np.arange(n * 4 * 5 * 3).reshape(n, 4, 5, 3) + num) % 256
    g.create_dataset("obs/agentview_image", data=img.astype(np.uint8), compression="gzip", chunks=(1, 4, 5, 3))
    g.create_dataset("obs/robot0_eef_pos", data=np.arange(n * 3, dtype=np.float64).reshape(n, 3))
    g.create_dataset("obs/robot0_gripper_qpos", data=np.ones((n, 2)))
    g.create_dataset("next_obs/robot0_eef_pos", data=np.zeros((n, 3)))
    g.create_dataset("dones", data=np.arange(n) == n - 1)
    g.create_dataset("rewards", data=np.zeros(n, dtype=np.float32))
    g.create_dataset("states/articulated/qpos", data=np.zeros((n, 9)))
data.attrs["total"] = np.int32(sum(lengths.values()))
data.create_dataset("not_a_demo", data=np.zeros(3))
f.create_dataset("mask/train", data=np.array([b"demo_1", b"demo_12"], dtype="S7"))
f.create_dataset("mask/valid", data=["demo_3"], dtype=h5py.string_dtype())
f.close()
)PY";

TEST(RobomimicInterop, ReadsFilesOtherToolsWrite) {
  if (plex::testing::PythonWithH5py().empty()) GTEST_SKIP() << "/usr/bin/python3 with h5py not found";
  TempDir dir;
  const std::string path = dir / "lift.hdf5";
  ASSERT_EQ(plex::testing::RunPython(dir, kForeignWrite, path), 0) << plex::testing::ReadText(dir / "py.log");
  RobomimicReader r(path);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.info().demos[0].name, "demo_1");
  EXPECT_EQ(r.info().demos[1].name, "demo_3");
  EXPECT_EQ(r.info().demos[2].name, "demo_12");
  EXPECT_EQ(r.info().total, 16);
  EXPECT_NE(r.info().env_args.find("\"Lift\""), std::string::npos);
  EXPECT_EQ(r.info().other_children, std::vector<std::string>{"not_a_demo"});
  EXPECT_EQ(r.info().demos[0].other_groups, std::vector<std::string>{"states"});
  EXPECT_EQ(r.MaskIndices("train"), (std::vector<size_t>{0, 2}));
  EXPECT_EQ(r.MaskIndices("valid"), (std::vector<size_t>{1}));
  ReadOptions o;
  o.image_keys = {"agentview_image"};
  o.lowdim_keys = {"robot0_eef_pos", "robot0_gripper_qpos"};
  o.read_states = true;  // "states" is a group here: skipped
  const Episode e = r.Read(1, o);
  EXPECT_EQ(e.length, 7);
  EXPECT_EQ(e.success, std::optional<bool>(false));
  EXPECT_EQ(r.Read(0, o).success, std::optional<bool>(true));
  EXPECT_EQ(e.actions.dim, 7);
  EXPECT_EQ(e.actions.data[0], 3.0);
  EXPECT_EQ(e.states.dim, 0);
  EXPECT_EQ(e.dones, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 1}));
  const auto& im = e.images.at("agentview_image");
  ASSERT_EQ(im.data.size(), 7u * 4 * 5 * 3);
  for (size_t i = 0; i < im.data.size(); ++i) ASSERT_EQ(im.data[i], (i + 3) % 256) << i;
  EXPECT_EQ(e.lowdim.at("robot0_eef_pos").data[5], 5.0);
  EXPECT_EQ(e.lowdim.at("robot0_gripper_qpos").dim, 2);
  EXPECT_EQ(e.model_file, "<mujoco model='m3'/>");
  const std::string text = FormatInspect(r.info());
  for (const char* s : {"demo_1=5 demo_3=7 demo_12=4", "chunked  gzip", "states/  (group, not read)", "success: True",
                        "mask valid: 1 demos", "repository_version"})
    EXPECT_NE(text.find(s), std::string::npos) << s << "\n" << text;
}

}  // namespace
}  // namespace plex::datasets
