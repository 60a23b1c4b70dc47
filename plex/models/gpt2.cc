#include "plex/models/gpt2.h"

#include <cmath>

#include "plex/models/batched_matmul.h"
#include "plex/models/dropout.h"
#include "plex/models/onednn_linear.h"

namespace plex::models {

torch::Tensor RelativePositionTable(const torch::Tensor& inv_freq, int64_t n) {
  auto pos = torch::arange(n - 1, -1, -1, inv_freq.options());  // [n] = n-1 ... 0
  auto angle = torch::outer(pos, inv_freq);                     // [n, H/2]
  return torch::cat({angle.sin(), angle.cos()}, -1);            // [n, H]
}

SelfAttentionImpl::SelfAttentionImpl(const GPT2Options& o) : o_(o) {
  const int64_t h = o.hidden(), d = o.hidden() / o.heads();
  qkv = register_module("qkv", torch::nn::Linear(h, 3 * h));
  proj = register_module("proj", torch::nn::Linear(h, h));
  if (o.relative()) {
    r_net = register_module("r_net", torch::nn::Linear(torch::nn::LinearOptions(h, h).bias(false)));
    r_w_bias = register_parameter("r_w_bias", torch::zeros({o.heads(), d}));
    r_r_bias = register_parameter("r_r_bias", torch::zeros({o.heads(), d}));
  }
  attn_drop = register_module("attn_drop", torch::nn::Dropout(o.attn_dropout()));
  resid_drop = register_module("resid_drop", torch::nn::Dropout(o.resid_dropout()));
}

namespace {

// the block's projections go through oneDNN (plex/models/onednn_linear.h)
torch::Tensor Apply(const torch::nn::Linear& l, const torch::Tensor& x) { return OnednnLinear(x, l->weight, l->bias); }

// torch::nn::Dropout's forward with the same draws, faster on CPU (plex/models/dropout.h)
torch::Tensor Drop(const torch::nn::Dropout& drop, const torch::Tensor& x) {
  return Dropout(x, drop->options.p(), drop->is_training());
}

// dropout of the rows `rows` (along `dim`) of a tensor whose full shape is `full`: the mask is
// drawn for the full shape, as torch::nn::Dropout draws it on CPU (bernoulli(1-p) / (1-p),
// times the input), then sliced, so the random stream and the kept values match the full pass
torch::Tensor DropRows(const torch::nn::Dropout& drop, const torch::Tensor& x, c10::IntArrayRef full, int64_t dim,
                       const TokenRows& rows) {
  const double p = drop->options.p();
  if (!drop->is_training() || p == 0) return x;
  auto noise = DropoutNoise(full, p, x.options());
  return x * noise.slice(dim, rows.start, rows.end(), rows.step);
}

}  // namespace

torch::Tensor SelfAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& additive_mask,
                                         const torch::Tensor& pos_table, torch::Tensor* scores_out,
                                         const std::optional<TokenRows>& rows) {
  const int64_t B = x.size(0), N = x.size(1), H = o_.hidden(), nh = o_.heads(), d = H / nh;
  const int64_t M = rows ? rows->count : N;  // queries
  auto heads = [&](const torch::Tensor& t) { return t.view({B, t.size(1), nh, d}).transpose(1, 2); };
  torch::Tensor q, k, v;  // [B,nh,M,d], [B,nh,N,d], [B,nh,N,d]
  if (rows) {
    TORCH_CHECK(rows->count >= 1 && rows->step >= 1 && rows->start >= 0 && rows->end() <= N,
                "attention rows out of range for ", N, " tokens");
    auto x_rows = x.slice(1, rows->start, rows->end(), rows->step);  // [B,M,H]
    q = heads(OnednnLinear(x_rows, qkv->weight.narrow(0, 0, H), qkv->bias.narrow(0, 0, H)));
    auto kv =
        OnednnLinear(x, qkv->weight.narrow(0, H, 2 * H), qkv->bias.narrow(0, H, 2 * H)).split(H, -1);  // 2 x [B,N,H]
    k = heads(kv[0]);
    v = heads(kv[1]);
  } else {
    auto qkv_out = Apply(qkv, x).split(H, -1);  // 3 x [B,N,H]
    q = heads(qkv_out[0]);
    k = heads(qkv_out[1]);
    v = heads(qkv_out[2]);
  }
  // query i's token position: i, or rows->start + i * rows->step
  auto query_pos = torch::arange(M, x.options().dtype(torch::kLong)).view({M, 1});  // [M,1]
  if (rows) query_pos = query_pos * rows->step + rows->start;
  auto key_pos = torch::arange(N, x.options().dtype(torch::kLong)).view({1, N});  // [1,N]

  torch::Tensor s;  // [B,nh,M,N]
  if (o_.relative()) {
    TORCH_CHECK(pos_table.defined() && pos_table.size(0) == N, "relative attention needs a position table of ", N,
                " rows");
    // content term (q_i + u) . k_j
    auto ac = BatchedMatmul(q + r_w_bias.view({1, nh, 1, d}), k.transpose(-1, -2));  // [B,nh,M,N]
    // position term (q_i + v) . r(i - j); table row r holds distance N-1-r, so the entry
    // for (i, j) is column N-1-i+j (only j <= i is kept; the causal mask overwrites the rest)
    auto r = OnednnLinear(pos_table, r_net->weight).view({N, nh, d}).permute({1, 2, 0});  // [nh,d,N]
    // one product per head over all B*M queries (the table is shared by the batch), not B*nh
    // small ones against an expanded copy of r
    auto qr = (q + r_r_bias.view({1, nh, 1, d})).transpose(0, 1).reshape({nh, B * M, d});  // [nh,B*M,d]
    auto bd_raw = BatchedMatmul(qr, r).view({nh, B, M, N}).transpose(0, 1);                // [B,nh,M,N]
    auto col = (N - 1 - query_pos + key_pos).clamp_max(N - 1).expand({B, nh, M, N});
    s = (ac + bd_raw.gather(-1, col)) / std::sqrt(static_cast<double>(d));
  } else {
    s = BatchedMatmul(q, k.transpose(-1, -2)) / std::sqrt(static_cast<double>(d));
  }
  // causal: replace (not add) future scores with the finite mask value, then add padding
  auto causal = key_pos <= query_pos;  // [M,N]
  s = torch::where(causal, s, torch::full({}, kMaskValue, s.options()));
  if (additive_mask.defined()) s = s + additive_mask;
  if (scores_out) *scores_out = s;

  auto p = torch::softmax(s, -1);
  p = rows ? DropRows(attn_drop, p, {B, nh, N, N}, 2, *rows) : Drop(attn_drop, p);
  auto y = BatchedMatmul(p, v).transpose(1, 2).reshape({B, M, H});  // [B,M,H]
  auto out = Apply(proj, y);                                        // [B,M,H]
  return rows ? DropRows(resid_drop, out, {B, N, H}, 1, *rows) : Drop(resid_drop, out);
}

BlockImpl::BlockImpl(const GPT2Options& o) {
  const int64_t h = o.hidden();
  auto ln = torch::nn::LayerNormOptions({h}).eps(1e-5);
  ln_1 = register_module("ln_1", torch::nn::LayerNorm(ln));
  attn = register_module("attn", SelfAttention(o));
  ln_2 = register_module("ln_2", torch::nn::LayerNorm(ln));
  mlp_fc = register_module("mlp_fc", torch::nn::Linear(h, 4 * h));
  mlp_proj = register_module("mlp_proj", torch::nn::Linear(4 * h, h));
  resid_drop = register_module("resid_drop", torch::nn::Dropout(o.resid_dropout()));
}

torch::Tensor BlockImpl::forward(const torch::Tensor& x, const torch::Tensor& additive_mask,
                                 const torch::Tensor& pos_table, torch::Tensor* scores,
                                 const std::optional<TokenRows>& rows) {
  auto res = rows ? x.slice(1, rows->start, rows->end(), rows->step) : x;  // [B,M,H]
  auto h = res + attn(ln_1(x), additive_mask, pos_table, scores, rows);
  auto m = Apply(mlp_proj, torch::relu(Apply(mlp_fc, ln_2(h))));
  return h + (rows ? DropRows(resid_drop, m, {x.size(0), x.size(1), x.size(2)}, 1, *rows) : Drop(resid_drop, m));
}

GPT2Impl::GPT2Impl(const GPT2Options& o) : o_(o) {
  embd_drop = register_module("embd_drop", torch::nn::Dropout(o.embd_dropout()));
  blocks = register_module("blocks", torch::nn::ModuleList());
  for (int64_t l = 0; l < o.layers(); ++l) blocks->push_back(Block(o));
  ln_f = register_module("ln_f", torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.hidden()}).eps(1e-5)));
  if (o.relative()) {
    auto k = torch::arange(0, o.hidden(), 2, torch::kFloat) / static_cast<double>(o.hidden());
    inv_freq = register_buffer("inv_freq", 1.0 / torch::pow(10000.0, k));  // [H/2]
  }
  InitGPT2Weights(*this);
}

torch::Tensor GPT2Impl::forward(const torch::Tensor& tokens, const torch::Tensor& mask,
                                const std::optional<TokenRows>& rows) {
  const int64_t B = tokens.size(0), N = tokens.size(1);
  TORCH_CHECK(tokens.dim() == 3 && tokens.size(2) == o_.hidden(), "GPT2 expects tokens [B,N,", o_.hidden(), "], got ",
              tokens.sizes());
  torch::Tensor additive;
  if (mask.defined()) {
    TORCH_CHECK(mask.sizes() == torch::IntArrayRef({B, N}), "GPT2 mask must be [", B, ",", N, "], got ", mask.sizes());
    additive = ((1.0 - mask.to(tokens.dtype())) * kMaskValue).view({B, 1, 1, N});  // [B,1,1,N]
  }
  torch::Tensor pos;
  if (o_.relative()) pos = RelativePositionTable(inv_freq, N);  // once, shared by all blocks
  auto x = Drop(embd_drop, tokens);
  const size_t L = blocks->size();
  for (size_t l = 0; l < L; ++l)
    x = blocks[l]->as<Block>()->forward(x, additive, pos, nullptr, l + 1 == L ? rows : std::nullopt);
  if (L == 0 && rows) x = x.slice(1, rows->start, rows->end(), rows->step);
  return ln_f(x);
}

void InitGPT2Weights(GPT2Impl& gpt) {
  torch::NoGradGuard no_grad;
  const double proj_std = 0.02 / std::sqrt(2.0 * gpt.options().layers());
  for (const auto& b : *gpt.blocks) {
    auto* blk = b->as<Block>();
    for (auto* lin : {blk->attn->qkv.get(), blk->attn->proj.get(), blk->mlp_fc.get(), blk->mlp_proj.get()}) {
      lin->weight.normal_(0.0, 0.02);
      lin->bias.zero_();
    }
    blk->attn->proj->weight.normal_(0.0, proj_std);
    blk->mlp_proj->weight.normal_(0.0, proj_std);
    if (blk->attn->r_net) {
      blk->attn->r_net->weight.normal_(0.0, 0.02);
      blk->attn->r_w_bias.normal_(0.0, 0.02);
      blk->attn->r_r_bias.normal_(0.0, 0.02);
    }
  }
}

}  // namespace plex::models
