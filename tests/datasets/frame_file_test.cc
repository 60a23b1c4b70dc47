// Frame files (datasets/io/frame_file.h): converted frames equal the HDF5 file's, the header
// round trip, and every way a frame file can be wrong (truncated, a flipped bit anywhere in the
// header or the frames, another format version, stale) named as an error, for both codecs
// (raw and zstd). Torch-free: also
// part of plex_datasets_io_tests (the sanitizer build). The lazy store on frame files, and
// conversions interrupted at every write, are tested in store_test.cc.
#include "datasets/io/frame_file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "tests/datasets/test_util.h"
#include "tests/error_of.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;
using plex::testing::ErrorOf;
using plex::testing::TempDir;
using plex::testing::TinyEpisode;

// Demos of `lengths` steps with two cameras: corner_image (TinyEpisode's) and wrist_image.
void WriteDemos(const std::string& path, const std::vector<int>& lengths, int salt = 0) {
  WriterOptions o;
  o.env_args = R"({"env_name": "reach", "type": 100, "env_kwargs": {}})";
  RobomimicWriter w(path, o);
  for (size_t i = 0; i < lengths.size(); ++i) {
    Episode e = TinyEpisode("demo_" + std::to_string(i), lengths[i], 6, 8, 3, static_cast<int>(i) + salt);
    ImageSeq wrist = e.images.at("corner_image");
    for (auto& v : wrist.data) v = static_cast<uint8_t>(255 - v);
    e.images["wrist_image"] = wrist;
    w.Add(e);
  }
  w.Finish({});
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void Put(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

FrameFileOptions Codec(FrameCodec c) {
  FrameFileOptions o;
  o.codec = c;
  return o;
}

// Byte offset of frame `i` (file order) of a zstd frame file.
uint64_t ZstdFrameAt(const FrameHeader& h, size_t i) {
  uint64_t at = h.header_bytes;
  for (size_t j = 0; j < i; ++j) at += h.sizes[j];
  return at;
}

class FrameFileCodec : public ::testing::TestWithParam<FrameCodec> {};
INSTANTIATE_TEST_SUITE_P(Codecs, FrameFileCodec, ::testing::Values(FrameCodec::kRaw, FrameCodec::kZstd),
                         [](const auto& info) { return std::string(FrameCodecName(info.param)); });

TEST_P(FrameFileCodec, FramesEqualTheHdf5FilesForEveryRange) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {9, 4, 13});
  const FrameFileResult r = WriteFrameFile(h5, Codec(GetParam()));
  EXPECT_TRUE(r.written);
  EXPECT_EQ(r.path, h5 + ".frames");
  EXPECT_EQ(r.trajectories, 3);
  EXPECT_EQ(r.frames, 26);
  EXPECT_EQ(r.raw_bytes, 2u * 26 * 6 * 8 * 3);
  FrameFile f(r.path);
  EXPECT_EQ(f.header().codec, GetParam());
  EXPECT_EQ(f.header().keys, (std::vector<std::string>{"corner_image", "wrist_image"}));  // every image key
  EXPECT_EQ(f.header().height, 6);
  EXPECT_EQ(f.header().width, 8);
  EXPECT_EQ(f.header().header_bytes % 4096, 0u);
  EXPECT_EQ(f.header().file_bytes, fs::file_size(r.path));
  EXPECT_EQ(r.bytes, f.header().file_bytes);
  if (GetParam() == FrameCodec::kRaw) {
    EXPECT_TRUE(f.header().sizes.empty());
    EXPECT_EQ(f.header().file_bytes, f.header().header_bytes + 2 * 26 * 6 * 8 * 3);
  } else {
    ASSERT_EQ(f.header().sizes.size(), 52u);
    EXPECT_EQ(f.header().file_bytes, ZstdFrameAt(f.header(), 52));
  }
  RobomimicReader reader(h5);
  const int64_t fb = 6 * 8 * 3;
  for (size_t t = 0; t < f.size(); ++t)
    for (size_t k = 0; k < 2; ++k) {
      const int64_t n = f.header().source.lengths[t];
      for (int64_t start = 0; start < n; ++start)
        for (int64_t count = 1; start + count <= n; ++count) {
          std::vector<uint8_t> want(count * fb), got(count * fb, 7);
          reader.ReadFrames(t, f.header().keys[k], start, count, want.data());
          f.ReadFrames(t, k, start, count, got.data());
          ASSERT_EQ(want, got) << "trajectory " << t << " key " << k << " [" << start << ", +" << count << ")";
        }
    }
  EXPECT_NO_THROW(f.CheckSource(h5, {"demo_0", "demo_1", "demo_2"}, {9, 4, 13}));
  EXPECT_NO_THROW(f.VerifyAll());
  // a range the file does not hold is an error, not a read past the trajectory
  std::vector<uint8_t> buf(20 * fb);
  EXPECT_NE(ErrorOf([&] { f.ReadFrames(1, 0, 2, 3, buf.data()); }).find("does not hold"), std::string::npos);
}

// Rendered-like frames (flat regions) do compress: the point of the codec.
TEST(FrameFile, ZstdShrinksFlatImagesAndReadsThemBack) {
  TempDir d;
  const std::string h5 = d / "flat.hdf5";
  WriterOptions wo;
  wo.env_args = R"({"env_name": "reach", "type": 100, "env_kwargs": {}})";
  RobomimicWriter w(h5, wo);
  Episode e = TinyEpisode("demo_0", 12, 84, 84);
  for (size_t i = 0; i < e.images["corner_image"].data.size(); ++i)
    e.images["corner_image"].data[i] = static_cast<uint8_t>(i / (84 * 3 * 20) * 40);  // bands of colour
  w.Add(e);
  w.Finish({});
  const FrameFileResult r = WriteFrameFile(h5, {});  // zstd by default
  EXPECT_LT(r.bytes - FrameFile(r.path).header().header_bytes, r.raw_bytes / 20) << r.bytes;
  std::vector<uint8_t> got(12 * 84 * 84 * 3);
  FrameFile(r.path).ReadFrames(0, 0, 0, 12, got.data());
  EXPECT_TRUE(got == e.images["corner_image"].data);
}

TEST(FrameFile, CamerasSelectKeysAndAnUpToDateFileIsKept) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6});
  FrameFileOptions o;
  o.keys = {"wrist"};  // a camera name stands for <name>_image
  EXPECT_TRUE(WriteFrameFile(h5, o).written);
  EXPECT_EQ(FrameFile(h5 + ".frames").header().keys, std::vector<std::string>{"wrist_image"});
  EXPECT_FALSE(WriteFrameFile(h5, o).written);  // up to date
  o.keys = {"corner_image", "wrist_image"};
  EXPECT_TRUE(WriteFrameFile(h5, o).written);  // lacked a key
  o.keys = {"wrist_image"};
  EXPECT_FALSE(WriteFrameFile(h5, o).written);  // holds it (and more)
  o.force = true;
  EXPECT_TRUE(WriteFrameFile(h5, o).written);
  o.force = false;
  o.codec = FrameCodec::kRaw;  // stored otherwise: rebuilt
  EXPECT_TRUE(WriteFrameFile(h5, o).written);
  EXPECT_EQ(FrameFile(h5 + ".frames").header().codec, FrameCodec::kRaw);
  EXPECT_FALSE(WriteFrameFile(h5, o).written);
  o.keys = {"side"};
  const std::string m = ErrorOf([&] { WriteFrameFile(h5, o); });
  EXPECT_NE(m.find("reach.hdf5: --cameras side: no such image key (image keys: corner_image, wrist_image)"),
            std::string::npos)
      << m;
}

TEST(FrameFile, HeaderRoundTrips) {
  FrameHeader h;
  h.height = 2;
  h.width = 3;
  h.keys = {"a_image"};
  h.source = {1234, 5678, {"demo_0", "demo_7"}, {2, 1}};
  h.header_bytes = 4096;
  h.offsets = {4096, 4096 + 2 * 18};
  h.checksums = {11, 22, 33};
  h.file_bytes = 4096 + 3 * 18;
  const std::string bytes = EncodeFrameHeader(h);
  ASSERT_EQ(bytes.size(), 4096u);
  const FrameHeader g = DecodeFrameHeader(bytes, h.file_bytes, "x.frames");
  EXPECT_EQ(g.codec, FrameCodec::kRaw);
  EXPECT_EQ(g.keys, h.keys);
  EXPECT_EQ(g.source.names, h.source.names);
  EXPECT_EQ(g.source.lengths, h.source.lengths);
  EXPECT_EQ(g.source.size, 1234u);
  EXPECT_EQ(g.source.mtime_ns, 5678);
  EXPECT_EQ(g.offsets, h.offsets);
  EXPECT_EQ(g.checksums, h.checksums);
  // offsets that leave a gap are refused even under a valid checksum
  h.offsets[1] += 18;
  h.file_bytes += 18;
  const std::string m = ErrorOf([&] { DecodeFrameHeader(EncodeFrameHeader(h), h.file_bytes, "x.frames"); });
  EXPECT_NE(m.find("x.frames: corrupt header: demo_7: a_image: frames at byte 4150, expected 4132"), std::string::npos)
      << m;
  // zstd: the compressed sizes lay out the frames
  h.codec = FrameCodec::kZstd;
  h.offsets = {4096, 4096 + 9 + 10};
  h.sizes = {9, 10, 11};
  h.file_bytes = 4096 + 30;
  const FrameHeader z = DecodeFrameHeader(EncodeFrameHeader(h), h.file_bytes, "x.frames");
  EXPECT_EQ(z.codec, FrameCodec::kZstd);
  EXPECT_EQ(z.sizes, h.sizes);
  EXPECT_EQ(z.offsets, h.offsets);
  EXPECT_EQ(z.checksums, h.checksums);
  auto error = [&](const FrameHeader& bad) {
    return ErrorOf([&] { DecodeFrameHeader(EncodeFrameHeader(bad), bad.file_bytes, "x.frames"); });
  };
  FrameHeader bad = h;
  bad.sizes = {9, 11, 11};  // the second trajectory then starts a byte later
  bad.file_bytes += 1;
  EXPECT_NE(error(bad).find("demo_7: a_image: frames at byte 4115, expected 4116"), std::string::npos) << error(bad);
  bad = h;
  bad.sizes = {9, 0, 21};
  EXPECT_NE(error(bad).find("frame 1 of the file has a compressed size of 0 bytes (1 to "), std::string::npos)
      << error(bad);
  bad = h;
  bad.sizes[2] = 12;  // past the end
  EXPECT_NE(error(bad).find("truncated: demo_7: a_image: 1 frames from byte 4115 run past the end"), std::string::npos)
      << error(bad);
}

TEST(FrameFile, TruncatedFilesAreNamed) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6});
  const std::string path = WriteFrameFile(h5, {}).path;
  const std::string whole = Bytes(path);
  const size_t header = FrameFile(path).header().header_bytes;
  for (size_t keep :
       {size_t{0}, size_t{10}, size_t{64}, size_t{100}, header - 1, header, header + 1, whole.size() - 1}) {
    Put(path, whole.substr(0, keep));
    const std::string m = ErrorOf([&] { FrameFile f(path); });
    EXPECT_NE(m.find(path + ": truncated: " + std::to_string(keep) + " bytes"), std::string::npos) << keep << ": " << m;
    EXPECT_NE(m.find("rebuild it with `plex frames --data " + h5 + "`"), std::string::npos) << m;
  }
  Put(path, whole + "x");
  EXPECT_NE(ErrorOf([&] { FrameFile f(path); }).find("(data appended to it?)"), std::string::npos);
  // cut after it was opened: the read says where the file ends
  Put(path, whole);
  FrameFile f(path);
  ::truncate(path.c_str(), static_cast<off_t>(header + 10));
  std::vector<uint8_t> buf(6 * 8 * 3);
  const std::string m = ErrorOf([&] { f.ReadFrames(0, 0, 0, 1, buf.data()); });
  EXPECT_NE(m.find("demo_0: corner_image: the file ends at byte " + std::to_string(header + 10)), std::string::npos)
      << m;
}

TEST(FrameFile, AFlippedBitAnywhereIsNamed) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 3});
  const std::string path = WriteFrameFile(h5, Codec(FrameCodec::kRaw)).path;
  const std::string whole = Bytes(path);
  const size_t header = FrameFile(path).header().header_bytes;
  // every byte of the header: the magic, the version, a size, or the checksum catches it
  // (flipped in place and back: rewriting the file 4096 times is slow)
  const int fd = ::open(path.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  for (size_t at = 0; at < header; ++at) {
    const char bad = static_cast<char>(whole[at] ^ (1 << (at % 8)));
    ASSERT_EQ(::pwrite(fd, &bad, 1, static_cast<off_t>(at)), 1);
    const std::string m = ErrorOf([&] { FrameFile f(path); });
    ASSERT_EQ(::pwrite(fd, &whole[at], 1, static_cast<off_t>(at)), 1);
    ASSERT_EQ(m.rfind(path + ": ", 0), 0u) << "byte " << at << ": " << m;
  }
  ::close(fd);
  std::string bad = whole;
  bad[0] = 'X';
  Put(path, bad);
  EXPECT_NE(ErrorOf([&] { FrameFile f(path); }).find("not a plex frame file"), std::string::npos);
  bad = whole;
  bad[8] = 1;  // the uncompressed-only format before zstd
  Put(path, bad);
  EXPECT_NE(ErrorOf([&] { FrameFile f(path); }).find("frame file format version 1, this plex reads version 2"),
            std::string::npos);
  bad = whole;
  bad[100] = static_cast<char>(bad[100] ^ 4);
  Put(path, bad);
  EXPECT_NE(ErrorOf([&] { FrameFile f(path); }).find("header checksum mismatch"), std::string::npos);
  // a frame's bytes: the read of that frame names it; VerifyAll finds it
  const size_t fb = 6 * 8 * 3;
  bad = whole;
  bad[header + 4 * fb + 17] = static_cast<char>(bad[header + 4 * fb + 17] ^ 1);  // demo_0, corner, frame 4
  Put(path, bad);
  FrameFile f(path);
  std::vector<uint8_t> buf(5 * fb);
  EXPECT_NO_THROW(f.ReadFrames(0, 0, 0, 4, buf.data()));
  std::string m = ErrorOf([&] { f.ReadFrames(0, 0, 2, 3, buf.data()); });
  EXPECT_NE(m.find(path + ": demo_0: corner_image: frame 4 does not match its checksum (the file is corrupt)"),
            std::string::npos)
      << m;
  m = ErrorOf([&] { f.VerifyAll(); });
  EXPECT_NE(m.find("frame 4 does not match its checksum"), std::string::npos) << m;
  Put(path, "{\"not\": \"frames\"}");
  EXPECT_NE(ErrorOf([&] { FrameFile g(path); }).find("not a plex frame file"), std::string::npos);
}

// zstd: every bit of a compressed frame either fails its read, naming the frame (zstd's own
// checks, or the checksum of what it decoded), or decodes to the true frame: never wrong bytes.
TEST(FrameFile, AFlippedBitInACompressedFrameIsNamedOrHarmless) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {6});
  const std::string path = WriteFrameFile(h5, {}).path;
  FrameFile clean(path);
  ASSERT_EQ(clean.header().codec, FrameCodec::kZstd);
  const size_t fb = 6 * 8 * 3;
  std::vector<uint8_t> want(3 * fb), got(3 * fb);
  clean.ReadFrames(0, 0, 2, 3, want.data());
  const uint64_t from = ZstdFrameAt(clean.header(), 4), to = ZstdFrameAt(clean.header(), 5);  // corner, frame 4
  const std::string whole = Bytes(path);
  int named = 0;
  for (uint64_t at = from; at < to; ++at)
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = whole;
      bad[at] = static_cast<char>(bad[at] ^ (1 << bit));
      Put(path, bad);
      FrameFile f(path);  // the header is intact
      std::fill(got.begin(), got.end(), 0);
      const std::string m = ErrorOf([&] { f.ReadFrames(0, 0, 2, 3, got.data()); });
      if (m == "(no error)") {
        EXPECT_TRUE(got == want) << "byte " << at << " bit " << bit << ": wrong frames without an error";
      } else {
        ++named;
        EXPECT_NE(m.find(path + ": demo_0: corner_image: frame 4 does "), std::string::npos) << m;
      }
    }
  EXPECT_GT(named, static_cast<int>(to - from) * 4) << "most flips must be caught";
}

TEST(FrameFile, RewrittenOrTouchedHdf5MakesItStale) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6});
  const std::string path = WriteFrameFile(h5, {}).path;
  auto check = [&] {
    const FrameSource now = CurrentSource(h5);
    FrameFile(path).CheckSource(h5, now.names, now.lengths);
  };
  EXPECT_EQ(ErrorOf(check), "(no error)");
  // the same bytes, a later mtime: stale (the identity is size + mtime + demos)
  fs::last_write_time(h5, fs::last_write_time(h5) + std::chrono::seconds(1));
  std::string m = ErrorOf(check);
  EXPECT_NE(m.find(path + ": stale: it was made from " + h5 + " at "), std::string::npos) << m;
  EXPECT_NE(m.find("rebuild it with `plex frames --data " + h5 + "`"), std::string::npos) << m;
  EXPECT_TRUE(WriteFrameFile(h5, {}).written);  // a stale file is rebuilt without --force
  EXPECT_EQ(ErrorOf(check), "(no error)");
  // other demos: the recorded list differs even when the caller's file identity is not consulted
  m = ErrorOf([&] { FrameFile(path).CheckSource(h5, {"demo_0", "demo_1"}, {5, 7}); });
  EXPECT_NE(m.find("stale: trajectory 1 is demo_1 of 6 frames here, demo_1 of 7 in"), std::string::npos) << m;
  WriteDemos(h5, {5, 6, 2});
  m = ErrorOf(check);
  EXPECT_NE(m.find("stale"), std::string::npos) << m;
}

TEST(FrameFile, DeadConversionsTemporariesAreRemovedAndLiveOnesKept) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5});
  // a pid that is not running: a child that has exited
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  const std::string dead = h5 + ".frames.tmp-" + std::to_string(child);
  const std::string live = h5 + ".frames.tmp-1";  // init: running
  Put(dead, "half a conversion");
  Put(live, "someone else's");
  WriteFrameFile(h5, {});
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_NO_THROW(FrameFile(h5 + ".frames").VerifyAll());
}

TEST(FrameFile, AConversionThatFailsAtAnyWriteLeavesNothing) {
  TempDir d;
  const std::string h5 = d / "reach.hdf5";
  WriteDemos(h5, {5, 6, 7});
  int64_t writes = 0;
  FrameFileOptions count;
  count.after_write = [&](int64_t n) { writes = n; };
  WriteFrameFile(h5, count);
  fs::remove(h5 + ".frames");
  ASSERT_EQ(writes, 1 + 3 * 2 + 1);  // placeholder, one block per demo and key, the header
  for (int64_t k = 1; k <= writes; ++k) {
    FrameFileOptions o;
    o.after_write = [k](int64_t n) {
      if (n == k) throw UserError("disk full (injected)");
    };
    EXPECT_EQ(ErrorOf([&] { WriteFrameFile(h5, o); }), "disk full (injected)");
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(d.path())) left.push_back(e.path().filename().string());
    EXPECT_EQ(left, std::vector<std::string>{"reach.hdf5"}) << "write " << k;
  }
}

}  // namespace
}  // namespace plex::datasets
