// gen-data on the registered "reach" task at a tiny size: files are deterministic per seed
// whatever the thread count, resumable, and refuse to mix settings.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "datasets/io/gen_data.h"
#include "datasets/io/hdf5.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "tests/datasets/h5_dump.h"
#include "tests/datasets/test_util.h"

namespace plex::datasets {
namespace {

using plex::testing::TempDir;

GenDataOptions Tiny(const std::string& out, int threads) {
  GenDataOptions o;
  o.tasks = "reach";
  o.kind = "play";
  o.episodes = 3;
  o.seed = 11;
  o.out_dir = out;
  o.threads = threads;
  o.image_size = 16;
  o.max_episode_steps = 25;
  o.valid_fraction = 0.34;
  o.progress = false;
  return o;
}

TEST(GenData, DeterministicAcrossThreadCountsAndResumable) {
  TempDir dir;
  const auto r1 = GenerateData(Tiny(dir / "a", 1));
  const auto r2 = GenerateData(Tiny(dir / "b", 3));
  ASSERT_EQ(r1.written.size(), 1u);
  EXPECT_EQ(r1.steps, r2.steps);
  RobomimicReader a(dir / "a/reach.hdf5"), b(dir / "b/reach.hdf5");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(nlohmann::json::parse(a.info().env_args).at("env_name"), "reach");
  EXPECT_NE(a.info().env_args.find(SuiteVersion()), std::string::npos);
  EXPECT_EQ(a.info().masks.at("valid").size(), 1u);
  EXPECT_EQ(a.info().masks.at("train").size(), 2u);
  ReadOptions o;
  o.image_keys = {"corner_image"};
  o.lowdim_keys = {"proprio", "state"};
  o.read_states = true;
  for (size_t i = 0; i < 3; ++i) {
    const Episode x = a.Read(i, o), y = b.Read(i, o);
    EXPECT_EQ(x.length, y.length);
    EXPECT_LE(x.length, 25);
    EXPECT_EQ(x.images.at("corner_image").data, y.images.at("corner_image").data);
    EXPECT_EQ(x.images.at("corner_image").height, 16);
    EXPECT_EQ(x.actions.data, y.actions.data);
    EXPECT_EQ(x.states.data, y.states.data);
    EXPECT_EQ(x.lowdim.at("proprio").dim, 8);
    EXPECT_EQ(x.lowdim.at("state").dim, 39);
    EXPECT_EQ(x.actions.dim, 4);
    EXPECT_EQ(x.dones.back(), 1);
    EXPECT_EQ(x.successes.size(), static_cast<size_t>(x.length));
    EXPECT_FALSE(x.model_file.empty());
    // noisy play actions: clipped to +-(1 - 1e-5)
    for (double v : x.actions.data) EXPECT_LE(std::abs(v), 1.0);
  }
  const auto& k = *a.info().demos[0].Find("next_obs/corner_image");
  EXPECT_EQ(k.shape[0], a.info().demos[0].num_samples);
  // different episodes differ
  EXPECT_NE(a.Read(0, o).actions.data, a.Read(1, o).actions.data);
  // Robomimic's loading steps, in Python, on the generated file
  if (!plex::testing::PythonWithH5py().empty()) {
    const char* check = R"PY(
import sys, json, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
mem = h5py.File("reference.h5", "w", driver="core", backing_store=False)
demos = sorted(f["data"].keys(), key=lambda e: int(e[5:]))
env = json.loads(f["data"].attrs["env_args"])
assert env["env_name"] == "reach" and env["env_kwargs"]["image_size"] == 16, env
assert sum(int(f["data/" + d].attrs["num_samples"]) for d in demos) == int(f["data"].attrs["total"])
for d in demos:
    g = f["data/" + d]
    n = int(g.attrs["num_samples"])
    img = g["obs/corner_image"][()]
    assert img.dtype == np.uint8 and img.shape == (n, 16, 16, 3) and img.std() > 5, (img.dtype, img.shape)
    assert g["next_obs/corner_image"].shape == (n, 16, 16, 3)
    assert (g["next_obs/proprio"][:-1] == g["obs/proprio"][1:]).all()
    assert g["actions"].shape == (n, 4) and g["obs/proprio"].shape == (n, 8) and g["obs/state"].shape == (n, 39)
    assert json.loads(g.attrs["ep_meta"])["task"] == "reach"
    # gzip 4, no shuffle, the writer's chunk rows; HDF5's own filter pipeline (through h5py)
    # stores the same compressed bytes for every chunk
    for key in ("obs/corner_image", "next_obs/corner_image", "obs/state", "actions", "states", "rewards", "dones"):
        ds = g[key]
        assert ds.compression == "gzip" and ds.compression_opts == 4 and not ds.shuffle, (key, ds.compression)
        rows = 8 if key.endswith("image") else 256 if ds.ndim == 2 else 4096
        assert ds.chunks == (min(n, rows),) + ds.shape[1:], (key, ds.chunks)
        ref = mem.create_dataset(d + "/" + key, data=ds[()], chunks=ds.chunks, compression="gzip", compression_opts=4)
        for row in range(0, n, ds.chunks[0]):
            at = (row,) + (0,) * (ds.ndim - 1)
            assert ds.id.read_direct_chunk(at) == ref.id.read_direct_chunk(at), (d, key, row)
train = [e.decode("utf-8") for e in np.array(f["mask/train"][:])]
valid = [e.decode("utf-8") for e in np.array(f["mask/valid"][:])]
assert sorted(train + valid, key=lambda e: int(e[5:])) == demos
)PY";
    EXPECT_EQ(plex::testing::RunPython(dir, check, dir / "a/reach.hdf5"), 0) << plex::testing::ReadText(dir / "py.log");
  }
  // resume: the finished file is skipped; other settings are refused; temp files are cleaned
  std::ofstream(dir / "a/reach.hdf5.tmp-99999") << "partial";
  const auto again = GenerateData(Tiny(dir / "a", 1));
  EXPECT_EQ(again.skipped.size(), 1u);
  EXPECT_TRUE(again.written.empty());
  EXPECT_FALSE(std::filesystem::exists(dir / "a/reach.hdf5.tmp-99999"));
  GenDataOptions more = Tiny(dir / "a", 1);
  more.episodes = 4;
  EXPECT_THROW(GenerateData(more), plex::UserError);
  GenDataOptions unknown = Tiny(dir / "c", 1);
  unknown.tasks = "reach,no-such-task";
  EXPECT_THROW(GenerateData(unknown), plex::UserError);
}

// The workers compress the chunks (RobomimicWriter::Add): 1 and 2 threads give the same file
// content object by object (values, attributes, chunk dims, filters, the compressed bytes of
// every chunk), in the layout the writer always had, and every chunk holds what HDF5's filter
// pipeline stores for the dataset's values (what the writer stored before).
TEST(GenData, OneAndTwoThreadsStoreTheFilterPipelinesChunks) {
  TempDir dir;
  GenDataOptions one = Tiny(dir / "one", 1), two = Tiny(dir / "two", 2);
  one.episodes = two.episodes = 4;
  GenerateData(one);
  GenerateData(two);
  const auto a = plex::testing::DumpFile(dir / "one/reach.hdf5");
  const auto b = plex::testing::DumpFile(dir / "two/reach.hdf5");
  EXPECT_EQ(a.groups, b.groups);
  EXPECT_EQ(a.attrs, b.attrs);
  ASSERT_EQ(a.datasets.size(), b.datasets.size());
  for (const auto& [name, x] : a.datasets) {
    ASSERT_EQ(b.datasets.count(name), 1u) << name;
    EXPECT_TRUE(x == b.datasets.at(name)) << name << " differs between 1 and 2 threads";
  }
  // the layout: deflate (filter 1, optional) at level 4 and nothing else, 8 frames or 256 / 4096
  // rows per chunk, masks contiguous
  const std::string gzip4 = "1(flags 1; 4) ";
  for (int i = 0; i < 4; ++i) {
    const std::string demo = "data/demo_" + std::to_string(i) + "/";
    const hsize_t n = a.datasets.at(demo + "actions").shape[0];
    EXPECT_EQ(a.datasets.at(demo + "obs/corner_image").chunk,
              (std::vector<hsize_t>{std::min<hsize_t>(n, 8), 16, 16, 3}));
    EXPECT_EQ(a.datasets.at(demo + "obs/corner_image").filters, gzip4);
    EXPECT_EQ(a.datasets.at(demo + "next_obs/state").chunk, (std::vector<hsize_t>{n, 39}));
    EXPECT_EQ(a.datasets.at(demo + "actions").chunk, (std::vector<hsize_t>{n, 4}));
    EXPECT_EQ(a.datasets.at(demo + "dones").chunk, (std::vector<hsize_t>{n}));
    EXPECT_EQ(a.datasets.at(demo + "rewards").filters, gzip4);
  }
  EXPECT_TRUE(a.datasets.at("mask/train").chunk.empty());
  EXPECT_EQ(a.datasets.at("mask/train").filters, "");
  // every chunk as HDF5's pipeline (H5Dwrite) stores it for the same values and properties
  h5::Handle f = h5::OpenFile(dir / "one/reach.hdf5", false);
  size_t chunked = 0;
  for (const auto& [name, x] : a.datasets) {
    if (x.chunk.empty()) continue;
    h5::Handle ds = h5::OpenDataset(f.id(), name, "reach.hdf5");
    EXPECT_TRUE(plex::testing::PipelineChunks(ds.id(), dir.path()) == x.chunks) << name;
    ++chunked;
  }
  EXPECT_EQ(chunked, 4u * 11);  // per demo: 5 at the top, 3 in obs/, 3 in next_obs/
}

// JSON has no infinity or NaN: gen-data writes null there, every JSON attribute of the file
// parses, and a rerun with the same settings resumes (null matches null).
TEST(GenData, NonFiniteNumbersAreWrittenAsNullAndReadBack) {
  TempDir dir;
  GenDataOptions o = Tiny(dir / "inf", 1);
  o.episodes = 2;
  o.noise_std = INFINITY;  // every action at a bound
  ASSERT_EQ(GenerateData(o).written.size(), 1u);
  RobomimicReader r(dir / "inf/reach.hdf5");
  EXPECT_EQ(nlohmann::json::parse(r.info().env_args).at("env_kwargs").at("image_size"), 16);
  h5::Handle f = h5::OpenFile(dir / "inf/reach.hdf5", false);
  h5::Handle data = h5::OpenGroup(f.id(), "data", "reach.hdf5");
  const auto settings = nlohmann::json::parse(h5::ReadStringAttr(data.id(), "plex_gen", "reach.hdf5").value_or(""));
  EXPECT_TRUE(settings.at("noise_std").is_null()) << settings;
  EXPECT_EQ(settings.at("episodes"), 2);
  ReadOptions ro;
  ro.image_keys = {"corner_image"};
  ro.read_images = false;
  const auto meta = nlohmann::json::parse(r.Read(0, ro).ep_meta);
  EXPECT_TRUE(meta.at("noise_std").is_null()) << meta;
  EXPECT_EQ(meta.at("task"), "reach");
  const auto again = GenerateData(o);
  EXPECT_EQ(again.skipped.size(), 1u);
  EXPECT_TRUE(again.written.empty());
}

}  // namespace
}  // namespace plex::datasets
