// GPT-2 transformer (pre-LN) over input embeddings, with optional Transformer-XL relative
// attention. Absolute and global position tables are added to the tokens by the caller
// (planner, executor, Decision Transformer), because which tokens get which vector is a
// property of the token layout, not of the transformer.
//
// Parameter names (reference names in brackets, see docs/reference-interop.md):
//   blocks.N.ln_1 / ln_2                  [h.N.ln_1 / ln_2]
//   blocks.N.attn.qkv  Linear(h, 3h)      [h.N.attn.c_attn, Conv1D: weight transposed]
//   blocks.N.attn.proj Linear(h, h)       [h.N.attn.c_proj, Conv1D]
//   blocks.N.attn.r_net Linear(h, h, no bias), r_w_bias/r_r_bias [heads, d]  (relative only)
//   blocks.N.mlp_fc Linear(h, 4h), blocks.N.mlp_proj Linear(4h, h)  [h.N.mlp.c_fc / c_proj]
//   ln_f                                  [ln_f]
#pragma once

#include <torch/torch.h>

#include <optional>

namespace plex::models {

// The reference's masking constant: finite so a fully padded query row stays finite.
constexpr double kMaskValue = -1e4;

struct GPT2Options {
  GPT2Options(int64_t hidden, int64_t layers, int64_t heads) : hidden_(hidden), layers_(layers), heads_(heads) {}
  TORCH_ARG(int64_t, hidden);
  TORCH_ARG(int64_t, layers);
  TORCH_ARG(int64_t, heads);
  TORCH_ARG(bool, relative) = false;  // Transformer-XL relative attention (no memory)
  TORCH_ARG(double, resid_dropout) = 0.2;
  TORCH_ARG(double, attn_dropout) = 0.2;
  TORCH_ARG(double, embd_dropout) = 0.1;
};

// The token positions start, start + step, ... (count of them) whose outputs a caller uses:
// the last block computes only their queries, attention rows, MLP and final LayerNorm (keys
// and values still come from every token). The planner wants its observation tokens, the
// executor its target tokens, deployment one token. With dropout on, the masks are drawn
// for the full shapes and then sliced, so the random stream and every kept value are what
// the full pass gives.
struct TokenRows {
  int64_t start = 0, step = 1, count = 0;
  int64_t end() const { return start + step * (count - 1) + 1; }  // one past the last row, for Slice
};

// Sinusoidal relative-position table for distances n-1, n-2, ..., 0 (row r holds distance
// n-1-r): concat(sin(d * inv_freq), cos(d * inv_freq)), sin block first.
torch::Tensor RelativePositionTable(const torch::Tensor& inv_freq, int64_t n);  // [n, H]

class SelfAttentionImpl : public torch::nn::Module {
 public:
  explicit SelfAttentionImpl(const GPT2Options& o);
  // x [B,N,H]; additive_mask [B,1,1,N] ((1-m)*-1e4) or undefined; pos_table [N,H] (relative
  // only). If scores is non-null it receives the pre-softmax scores [B,heads,N,N]. With
  // `rows`, only those queries: [B,M,H] out, scores [B,heads,M,N].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& additive_mask, const torch::Tensor& pos_table,
                        torch::Tensor* scores = nullptr, const std::optional<TokenRows>& rows = std::nullopt);

  torch::nn::Linear qkv{nullptr}, proj{nullptr}, r_net{nullptr};
  torch::Tensor r_w_bias, r_r_bias;  // [heads, d]

 private:
  GPT2Options o_;
  torch::nn::Dropout attn_drop{nullptr}, resid_drop{nullptr};
};
TORCH_MODULE(SelfAttention);

class BlockImpl : public torch::nn::Module {
 public:
  explicit BlockImpl(const GPT2Options& o);
  // [B,N,H], or [B,M,H] at `rows` only
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& additive_mask, const torch::Tensor& pos_table,
                        torch::Tensor* scores = nullptr, const std::optional<TokenRows>& rows = std::nullopt);

  torch::nn::LayerNorm ln_1{nullptr}, ln_2{nullptr};
  SelfAttention attn{nullptr};
  torch::nn::Linear mlp_fc{nullptr}, mlp_proj{nullptr};

 private:
  torch::nn::Dropout resid_drop{nullptr};
};
TORCH_MODULE(Block);

class GPT2Impl : public torch::nn::Module {
 public:
  explicit GPT2Impl(const GPT2Options& o);
  // tokens [B,N,H] (embeddings, position vectors already added where the layout wants
  // them); mask [B,N] with 1 = real token, 0 = left padding, or undefined = all real.
  // [B,N,H], or [B,M,H] at `rows` only (see TokenRows).
  torch::Tensor forward(const torch::Tensor& tokens, const torch::Tensor& mask = {},
                        const std::optional<TokenRows>& rows = std::nullopt);

  const GPT2Options& options() const { return o_; }

  torch::nn::ModuleList blocks{nullptr};
  torch::nn::LayerNorm ln_f{nullptr};
  torch::Tensor inv_freq;  // buffer [H/2], relative only

 private:
  GPT2Options o_;
  torch::nn::Dropout embd_drop{nullptr};
};
TORCH_MODULE(GPT2);

// Initialises Linear weights N(0, 0.02), biases 0, LayerNorm 1/0 (GPT-2's scheme), and
// c_proj-style output projections N(0, 0.02/sqrt(2*layers)) as in GPT-2.
void InitGPT2Weights(GPT2Impl& gpt);

}  // namespace plex::models
