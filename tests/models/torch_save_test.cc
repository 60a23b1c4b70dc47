// Reading torch.save files: the state_dicts the authors' trainer writes (OrderedDict with
// _metadata), in the zip and legacy formats; strided views, offsets and dtypes; and every
// truncation and many corruptions of them rejected as a UserError, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/models/torch_save.h"

namespace plex::models {
namespace {

const std::string kDir = std::string(PLEX_SOURCE_DIR) + "/tests/data/torch_save/";

void ExpectFixture(const TensorDictFile& f) {
  const auto& t = f.tensors;
  ASSERT_EQ(t.size(), 9u);
  EXPECT_EQ(f.order.front(), "lin.weight");  // the file's order, not sorted
  EXPECT_EQ(f.order.back(), "tail");
  const torch::Tensor w = torch::arange(6, torch::kFloat32).view({2, 3}) / 4;
  EXPECT_TRUE(torch::equal(t.at("lin.weight"), w));
  EXPECT_TRUE(torch::equal(t.at("lin.weight_t"), w.t()));
  EXPECT_EQ(t.at("lin.bias").scalar_type(), torch::kFloat64);
  EXPECT_DOUBLE_EQ(t.at("lin.bias")[1].item<double>(), 2.25);
  EXPECT_EQ(t.at("bn.num_batches_tracked").dim(), 0);
  EXPECT_EQ(t.at("bn.num_batches_tracked").item<int64_t>(), 7);
  EXPECT_TRUE(torch::equal(t.at("attn.bias"), torch::tril(torch::ones({3, 3}, torch::kUInt8)).view({1, 1, 3, 3})));
  EXPECT_EQ(t.at("flags").scalar_type(), torch::kBool);
  EXPECT_FALSE(t.at("flags")[1].item<bool>());
  EXPECT_EQ(t.at("half").scalar_type(), torch::kFloat16);
  EXPECT_FLOAT_EQ(t.at("half")[1].item<float>(), -2.0f);
  EXPECT_EQ(t.at("empty").sizes(), (std::vector<int64_t>{0, 4}));
  EXPECT_TRUE(torch::equal(t.at("tail"), torch::arange(4, 7, torch::kInt32)));
}

TEST(TorchSave, ReadsOrderedDictStateDictZipAndLegacy) {
  auto zip = ReadTensorDictFile(kDir + "state_dict_zip.pt");
  EXPECT_EQ(zip.format, "zip");
  ExpectFixture(zip);
  auto legacy = ReadTensorDictFile(kDir + "state_dict_legacy.pt");
  EXPECT_EQ(legacy.format, "legacy");
  ExpectFixture(legacy);
  ExpectFixture(ReadTensorDictFile(kDir + "plain_dict.pt"));
  // nn.Parameter values (torch._utils._rebuild_parameter) are read as tensors
  EXPECT_TRUE(
      torch::equal(LoadTensorDict(kDir + "parameter.pt").at("p"), torch::arange(6, torch::kFloat32).view({2, 3}) / 4));
}

std::string ErrorOf(const std::string& path) {
  try {
    LoadTensorDict(path);
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

TEST(TorchSave, OtherObjectsAreNamedErrors) {
  EXPECT_NE(
      ErrorOf(kDir + "training_checkpoint.pt").find("entry 'model' is a dict, not a tensor (a training checkpoint?"),
      std::string::npos)
      << ErrorOf(kDir + "training_checkpoint.pt");
  EXPECT_NE(ErrorOf(kDir + "list.pt").find("holds a list, expected a dict of tensors"), std::string::npos);
  EXPECT_NE(ErrorOf(kDir + "no_such_file.pt").find("no_such_file.pt"), std::string::npos);
  EXPECT_NE(ErrorOf(kDir).find("is a directory"), std::string::npos);
}

// Every prefix of a valid file is an error naming the file; nothing crashes or allocates
// from a claimed size. Every single-byte change either reads or is a UserError.
TEST(TorchSave, EveryTruncationAndByteFlipIsHandled) {
  const std::string tmp = ::testing::TempDir() + "plex_torch_save_cut.pt";
  for (const char* name : {"state_dict_legacy.pt", "state_dict_zip.pt"}) {
    const std::string bytes = ReadFile(kDir + name);
    for (size_t n = 0; n < bytes.size(); ++n) {
      std::ofstream(tmp, std::ios::binary | std::ios::trunc) << bytes.substr(0, n);
      const std::string e = ErrorOf(tmp);
      EXPECT_NE(e.find(tmp), std::string::npos) << name << " cut at " << n << ": " << e;
    }
    int read = 0, refused = 0;
    for (size_t i = 0; i < bytes.size(); ++i) {
      std::string flipped = bytes;
      flipped[i] = static_cast<char>(flipped[i] ^ 0x5a);
      std::ofstream(tmp, std::ios::binary | std::ios::trunc) << flipped;
      try {
        LoadTensorDict(tmp);
        ++read;
      } catch (const UserError&) {
        ++refused;
      }
    }
    EXPECT_GT(refused, 0) << name;
    EXPECT_GT(read, 0) << name;  // flips inside tensor data read as other values
  }
  std::filesystem::remove(tmp);
}

TEST(TorchSave, SavedDictReadsBack) {
  const std::string path = ::testing::TempDir() + "plex_torch_save_roundtrip.pt";
  TensorMap t = {{"a", torch::arange(12, torch::kFloat32).view({3, 4}).t()}, {"b", torch::tensor(int64_t{3})}};
  SaveTensorDict(t, path);
  const TensorMap back = LoadTensorDict(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(torch::equal(back.at("a"), t.at("a")));
  EXPECT_EQ(back.at("b").item<int64_t>(), 3);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace plex::models
