// The atomic writer, the recovery of what killed writes leave behind, and the output-path
// rules (plex/core/files.h). Interruption at every fault point of real runs is tested by
// tests/reliability/interrupt.py; these tests pin the pieces.
#include "plex/core/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "plex/core/error.h"
#include "plex/core/hash.h"
#include "tests/error_of.h"
#include "tests/temp_dir.h"

namespace plex {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::TempDir;

void Touch(const std::string& path, const std::string& text = "x") {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

TEST(Files, WriteFileAtomicReplacesAFileAndLeavesNoTemporary) {
  TempDir d;
  WriteFileAtomic(d / "a.txt", "one");
  WriteFileAtomic(d / "a.txt", "two");
  EXPECT_EQ(ReadFile(d / "a.txt"), "two");
  EXPECT_EQ(std::distance(fs::directory_iterator(d.path()), fs::directory_iterator()), 1);
}

TEST(Files, AFileIsNeverWrittenOverADirectory) {
  TempDir d;
  Touch(d / "results/mine.txt", "user data");
  const std::string m = ErrorOf([&] { WriteFileAtomic(d / "results", "export"); });
  EXPECT_NE(m.find("results: is a directory"), std::string::npos) << m;
  EXPECT_EQ(ReadFile(d / "results/mine.txt"), "user data");
}

TEST(Files, ADirectoryReplacesADirectoryButNeverAFile) {
  TempDir d;
  auto write_dir = [&](const std::string& text) {
    WriteAtomically(
        d / "ck",
        [&](const std::string& tmp) {
          fs::create_directories(tmp);
          std::ofstream(fs::path(tmp) / "f") << text;
        },
        OutputKind::kDirectory);
  };
  write_dir("1");
  write_dir("2");
  EXPECT_EQ(ReadFile(d / "ck/f"), "2");
  EXPECT_FALSE(fs::exists(d / ("ck.old-" + std::to_string(::getpid()))));
  Touch(d / "file");
  EXPECT_THROW(WriteAtomically(
                   d / "file", [](const std::string& tmp) { fs::create_directories(tmp); }, OutputKind::kDirectory),
               UserError);
  EXPECT_EQ(ReadFile(d / "file"), "x");
}

TEST(Files, AFailedWriteLeavesThePreviousVersionAndNoTemporary) {
  TempDir d;
  WriteFileAtomic(d / "a", "old");
  EXPECT_THROW(WriteAtomically(d / "a",
                               [](const std::string& tmp) {
                                 std::ofstream(tmp) << "half";
                                 throw UserError("disk full");
                               }),
               UserError);
  EXPECT_EQ(ReadFile(d / "a"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(d.path()), fs::directory_iterator()), 1);
}

// a kill between the two renames of a directory replacement leaves only "<name>.old-<pid>"
// (and maybe the complete temporary): recovery restores the old version and removes the rest
TEST(Files, RecoverRestoresADirectoryMovedAsideAndRemovesStaleTemporaries) {
  TempDir d;
  const std::string dead = "999999999";  // no such process
  Touch(d / ("latest.old-" + dead + "/model.pt"), "weights");
  Touch(d / ("latest.tmp-" + dead + "/model.pt"), "newer");
  Touch(d / ("metrics.csv.tmp-" + dead), "half");
  Touch(d / ("best.old-" + dead + "/model.pt"), "stale");
  Touch(d / "best/model.pt", "current");
  const auto said = RecoverAtomic(d.path());
  EXPECT_EQ(said.size(), 4u);
  EXPECT_EQ(ReadFile(d / "latest/model.pt"), "weights");
  EXPECT_EQ(ReadFile(d / "best/model.pt"), "current");
  for (const auto& e : fs::directory_iterator(d.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_FALSE(fs::exists(d / ("best.old-" + dead)));
  EXPECT_TRUE(RecoverAtomic(d.path()).empty());  // nothing left to do
}

TEST(Files, RecoverLeavesTheTemporariesOfRunningProcessesAlone) {
  TempDir d;
  const std::string live = d / ("x.tmp-" + std::to_string(::getppid()));  // our parent runs
  Touch(live);
  EXPECT_TRUE(RecoverAtomic(d.path()).empty());
  EXPECT_TRUE(fs::exists(live));
}

TEST(Files, CheckOutputFileRefusesDirectoriesAndInputs) {
  TempDir d;
  Touch(d / "ck/model.pt");
  Touch(d / "data.hdf5");
  EXPECT_NE(ErrorOf([&] { CheckOutputFile(d / "ck", {d / "ck"}, "--out"); }).find("would overwrite the input"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { CheckOutputFile(d / "ck", {}, "--out"); }).find("is a directory"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { CheckOutputFile(d / "ck/model.pt", {d / "ck"}, "--out"); }).find("into the input directory"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { CheckOutputFile(d / "ck/new.pt", {d / "ck"}, "--out"); }).find("into the input directory"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { CheckOutputFile(d / "./data.hdf5", {d / "data.hdf5"}, "--csv"); }).find("--csv"),
            std::string::npos);
  EXPECT_NO_THROW(CheckOutputFile(d / "policy.pt", {d / "ck"}, "--out"));
  EXPECT_NO_THROW(CheckOutputFile(d / "ck2/policy.pt", {d / "ck"}, "--out"));
}

TEST(Files, ReadFileNamesWhatIsWrong) {
  TempDir d;
  EXPECT_NE(ErrorOf([&] { ReadFile(d / "missing"); }).find("missing: cannot open"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadFile(d.path()); }).find("is a directory"), std::string::npos);
}

TEST(Hash, Fnv1a64MatchesTheReferenceValuesAndFiles) {
  EXPECT_EQ(HashFnv1a64(""), 0xcbf29ce484222325ull);  // the FNV-1a 64 offset basis
  EXPECT_EQ(HashFnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(HashFnv1a64("foobar"), 0x85944171f73967e8ull);
  TempDir d;
  WriteFileAtomic(d / "f", "foobar");
  EXPECT_EQ(HashFileFnv1a64(d / "f"), "85944171f73967e8");
  EXPECT_EQ(SplitMix64(0), 0xe220a8397b1dcdafull);  // splitmix64's first output for state 0
}

}  // namespace
}  // namespace plex
