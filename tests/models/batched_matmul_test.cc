// BatchedMatmul (plex/models/batched_matmul.h): torch::matmul's values and gradients bit for bit
// on the attention's operands (views of transposed heads, transposed keys, a shared table
// expanded over the batch, one query row), on operands it must copy first, and on the edges
// (K = 0, empty); torch::matmul itself for what it does not handle.
#include "plex/models/batched_matmul.h"

#include <gtest/gtest.h>

namespace plex::models {
namespace {

struct Case {
  const char* name;
  torch::Tensor a, b;                                         // leaves
  std::function<torch::Tensor(const torch::Tensor&)> fa, fb;  // the views the product sees
};

// heads(x) as the attention forms them: [B,T,nh*d] -> [B,nh,T,d], a strided view
torch::Tensor Heads(const torch::Tensor& x, int64_t nh) {
  return x.view({x.size(0), x.size(1), nh, x.size(2) / nh}).transpose(1, 2);
}

std::vector<Case> Cases() {
  torch::manual_seed(3);
  auto r = [](std::vector<int64_t> s) { return torch::randn(s).requires_grad_(true); };
  auto same = [](const torch::Tensor& t) { return t; };
  auto heads = [](const torch::Tensor& t) { return Heads(t, 4); };
  auto keys_t = [](const torch::Tensor& t) { return Heads(t, 4).transpose(-1, -2); };
  return {
      {"query_times_keys", r({2, 61, 256}), r({2, 61, 256}), heads, keys_t},
      {"one_query_row", r({1, 1, 256}), r({1, 90, 256}), heads, keys_t},
      {"probabilities_times_values", r({2, 4, 30, 61}), r({2, 61, 256}), same, heads},
      {"contiguous_3d", r({8, 33, 64}), r({8, 64, 17}), same, same},
      {"table_shared_by_the_batch", r({3, 4, 20, 64}), r({4, 64, 20}), same,
       [](const torch::Tensor& t) {
         return t.unsqueeze(0).expand({3, 4, 64, 20});
       }},
      {"copied_first", r({2, 10, 28}), r({2, 14, 9}),
       [](const torch::Tensor& t) { return t.slice(2, 0, 28, 2); },  // column stride 2: neither layout
       [](const torch::Tensor& t) { return t.transpose(-1, -2).contiguous().transpose(-1, -2); }},  // column-major
      {"one_column", r({2, 64, 40}), r({2, 40, 1}), same, same},
      {"under_400_multiply_adds_a_slice", r({2, 5, 7}), r({2, 7, 9}), same, same},  // torch's own loop
  };
}

TEST(BatchedMatmul, ValuesAndGradientsAreTorchsBitForBit) {
  // Debian's LibTorch (no MKL, OpenBLAS's sgemm_): the path under test, not the fallback
  if (at::hasMKL()) GTEST_SKIP() << "an MKL build: BatchedMatmul is torch::matmul";
  ASSERT_TRUE(FastBatchedMatmulAvailable());
  for (const Case& c : Cases()) {
    auto want = torch::matmul(c.fa(c.a), c.fb(c.b));
    auto g = torch::randn(want.sizes());
    auto wa = torch::autograd::grad({want}, {c.a, c.b}, {g});
    auto got = BatchedMatmul(c.fa(c.a), c.fb(c.b));
    EXPECT_TRUE(got.is_contiguous()) << c.name;
    ASSERT_EQ(got.sizes(), want.sizes()) << c.name;
    EXPECT_TRUE(torch::equal(got, want)) << c.name << ": " << (got - want).abs().max().item<float>();
    auto ga = torch::autograd::grad({got}, {c.a, c.b}, {g});
    EXPECT_TRUE(torch::equal(ga[0], wa[0])) << c.name << " d/da: " << (ga[0] - wa[0]).abs().max().item<float>();
    EXPECT_TRUE(torch::equal(ga[1], wa[1])) << c.name << " d/db: " << (ga[1] - wa[1]).abs().max().item<float>();
  }
}

TEST(BatchedMatmul, EdgesAndFallbacks) {
  // K = 0: zeros; an empty batch: empty
  EXPECT_TRUE(torch::equal(BatchedMatmul(torch::randn({2, 3, 0}), torch::randn({2, 0, 4})), torch::zeros({2, 3, 4})));
  EXPECT_EQ(BatchedMatmul(torch::randn({0, 3, 5}), torch::randn({0, 5, 4})).sizes(), (std::vector<int64_t>{0, 3, 4}));
  // double, and the switch off: torch::matmul
  auto a = torch::randn({2, 3, 5}, torch::kDouble), b = torch::randn({2, 5, 4}, torch::kDouble);
  EXPECT_TRUE(torch::equal(BatchedMatmul(a, b), torch::matmul(a, b)));
  SetFastBatchedMatmul(false);
  auto x = torch::randn({2, 4, 7, 8}), y = torch::randn({2, 4, 8, 3});
  EXPECT_TRUE(torch::equal(BatchedMatmul(x, y), torch::matmul(x, y)));
  SetFastBatchedMatmul(true);
  // shapes that do not multiply are an error naming them
  try {
    BatchedMatmul(torch::randn({2, 3, 5}), torch::randn({3, 5, 4}));
    FAIL() << "no error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot multiply [2, 3, 5] by [3, 5, 4]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace plex::models
