#include "plex/models/gpt2.h"

#include <gtest/gtest.h>

#include "plex/models/reference_interop.h"
#include "tests/golden.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using plex::testing::Golden;
using plex::testing::WithPrefix;

GPT2Options BlockOpts() { return GPT2Options(32, 1, 2).relative(true); }

TEST(RelativeAttentionBlock, MatchesReferenceWithAndWithoutPadding) {
  const auto& g = Golden("relattn_block");
  Block block(BlockOpts());
  ImportReferenceBlock(*block, WithPrefix(g, "state_dict"), "");
  block->eval();
  auto x = g.at("input/x");
  auto pos = g.at("input/pos_enc");
  // our position table equals the one the reference computed
  auto inv_freq = g.at("state_dict/position_encoder.inv_freq");
  EXPECT_TRUE(AllClose(RelativePositionTable(inv_freq, 7), pos, 1e-6));

  torch::NoGradGuard ng;
  torch::Tensor scores;
  auto y = block->forward(x, {}, pos, &scores);
  EXPECT_TRUE(AllClose(y, g.at("output/y"), 1e-5));
  EXPECT_TRUE(AllClose(scores, g.at("inter/scores"), 1e-4));
  auto attn_out = block->attn->forward(block->ln_1(x), {}, pos);
  EXPECT_TRUE(AllClose(attn_out, g.at("inter/attn_out"), 1e-5));

  torch::Tensor scores_m;
  auto ym = block->forward(x, g.at("input/additive_mask"), pos, &scores_m);
  EXPECT_TRUE(AllClose(ym, g.at("output/y_masked"), 1e-5));
  EXPECT_TRUE(AllClose(scores_m, g.at("inter/scores_masked"), 1e-4));
}

TEST(GPT2, CausalityAllPositionModes) {
  for (bool relative : {false, true}) {
    torch::manual_seed(0);
    GPT2 gpt(GPT2Options(16, 2, 2).relative(relative));
    gpt->eval();
    auto x = torch::randn({2, 9, 16});
    auto y = gpt->forward(x);
    auto x2 = x.clone();
    x2.index_put_({torch::indexing::Slice(), 6}, torch::randn({2, 16}));  // change token 6
    auto y2 = gpt->forward(x2);
    using torch::indexing::Slice;
    EXPECT_TRUE(AllClose(y.index({Slice(), Slice(0, 6)}), y2.index({Slice(), Slice(0, 6)}), 0.0))
        << "relative=" << relative;
    EXPECT_FALSE(AllClose(y.index({Slice(), 6}), y2.index({Slice(), 6}), 1e-6));
  }
}

TEST(GPT2, LeftPaddingLeavesRealTokensUnchanged) {
  using torch::indexing::Slice;
  for (bool relative : {false, true}) {
    torch::manual_seed(1);
    GPT2 gpt(GPT2Options(16, 2, 2).relative(relative));
    gpt->eval();
    auto real = torch::randn({1, 5, 16});
    auto pad = torch::randn({1, 3, 16}) * 5;  // garbage in padded slots
    auto padded = torch::cat({pad, real}, 1);
    auto mask = torch::cat({torch::zeros({1, 3}), torch::ones({1, 5})}, 1);
    auto y_pad = gpt->forward(padded, mask).index({Slice(), Slice(3)});
    if (relative) {
      // relative encoding sees only distances, so the real tokens alone give the same output
      EXPECT_TRUE(AllClose(y_pad, gpt->forward(real), 1e-5));
    }
    // changing what sits in the padded slots changes no real output (both modes)
    auto padded2 = torch::cat({torch::randn({1, 3, 16}), real}, 1);
    EXPECT_TRUE(AllClose(gpt->forward(padded2, mask).index({Slice(), Slice(3)}), y_pad, 1e-5));
    EXPECT_TRUE(torch::isfinite(gpt->forward(padded, mask)).all().item<bool>());
  }
}

// The last block computing only some rows gives those rows of the full pass, in eval and,
// with the same seed, in training (the dropout masks are drawn for the full shapes), and the
// same gradients flow back.
TEST(GPT2, TokenRowsAreTheFullPassRows) {
  using torch::indexing::Slice;
  for (bool relative : {false, true}) {
    for (bool training : {false, true}) {
      for (const TokenRows rows : {TokenRows{2, 2, 4}, TokenRows{1, 3, 3}, TokenRows{8, 3, 1}}) {
        torch::manual_seed(2);
        GPT2 gpt(GPT2Options(16, 2, 2).relative(relative).resid_dropout(0.3).attn_dropout(0.3).embd_dropout(0.2));
        gpt->train(training);
        auto x = torch::randn({3, 9, 16}, torch::requires_grad());
        auto mask = torch::ones({3, 9});
        mask.index_put_({0, Slice(0, 2)}, 0);  // left padding in one window
        torch::manual_seed(7);
        auto full = gpt->forward(x, mask).index({Slice(), Slice(rows.start, rows.end(), rows.step)});
        auto g_full = torch::autograd::grad({full.sum()}, {x})[0];
        torch::manual_seed(7);
        auto part = gpt->forward(x, mask, rows);
        auto g_part = torch::autograd::grad({part.sum()}, {x})[0];
        const std::string what = "relative=" + std::to_string(relative) + " training=" + std::to_string(training) +
                                 " rows from " + std::to_string(rows.start);
        ASSERT_EQ(part.sizes(), full.sizes()) << what;
        EXPECT_TRUE(AllClose(part, full, 1e-5)) << what;
        EXPECT_TRUE(AllClose(g_part, g_full, 1e-5)) << what;
      }
    }
  }
}

}  // namespace
}  // namespace plex::models
