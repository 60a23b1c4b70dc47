#include "plex/export/torchscript.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/config.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/models/decision_transformer.h"
#include "plex/models/plex_model.h"

namespace plex::exporting {
namespace {

namespace jit = torch::jit;
using models::ModelConfig;

constexpr const char* kFormat = "plex-torchscript-1";
constexpr const char* kSignature =
    "forward(images: List[Tensor], goal: List[Tensor], proprio: Tensor, mask: Tensor, "
    "timesteps: Tensor) -> Tensor";
// TorchScript source spells dtypes as ScalarType numbers (the C++ resolver has no torch.int64)
constexpr int kInt64 = static_cast<int>(at::kLong);

// A float literal TorchScript reads back to the same double.
std::string Lit(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string Str(int64_t v) { return std::to_string(v); }

// Copies `t` so the export shares no storage (or device) with the live model.
torch::Tensor Copy(const torch::Tensor& t) { return t.detach().to(torch::kCPU).clone().contiguous(); }

// Each scripted module is its own class, named after its place in the tree, so no two
// modules share a type and every method is defined once.
jit::Module NewModule(const std::string& path) {
  std::string name = path;
  std::replace(name.begin(), name.end(), '.', '_');
  return jit::Module(c10::QualifiedName("__torch__.plex_export." + name));
}

void Define(jit::Module& m, const std::string& src) {
  try {
    m.define(src);
  } catch (const c10::Error& e) {
    // a bug of this exporter, not of the user's input: show the source that failed
    TORCH_CHECK(false, "plex export: TorchScript compilation failed for ", m.type()->name()->qualifiedName(), ": ",
                e.what_without_backtrace(), "\n--- source ---\n", src);
  }
}

// ---- layers -------------------------------------------------------------------------------

jit::Module Linear(const std::string& path, torch::nn::LinearImpl& l) {
  auto m = NewModule(path);
  m.register_parameter("weight", Copy(l.weight), false);
  if (l.bias.defined()) {
    m.register_parameter("bias", Copy(l.bias), false);
    Define(m, "def forward(self, x: Tensor) -> Tensor:\n  return torch.linear(x, self.weight, self.bias)\n");
  } else {
    Define(m, "def forward(self, x: Tensor) -> Tensor:\n  return torch.linear(x, self.weight)\n");
  }
  return m;
}

jit::Module LayerNorm(const std::string& path, torch::nn::LayerNormImpl& l) {
  auto m = NewModule(path);
  const auto& shape = l.options.normalized_shape();
  TORCH_CHECK(shape.size() == 1 && l.options.elementwise_affine(), "plex export: unexpected LayerNorm at ", path);
  m.register_parameter("weight", Copy(l.weight), false);
  m.register_parameter("bias", Copy(l.bias), false);
  Define(m, "def forward(self, x: Tensor) -> Tensor:\n  return torch.layer_norm(x, [" + Str(shape[0]) +
                "], self.weight, self.bias, " + Lit(l.options.eps()) + ", False)\n");
  return m;
}

jit::Module Conv2d(const std::string& path, torch::nn::Conv2dImpl& c) {
  auto m = NewModule(path);
  const auto& o = c.options;
  TORCH_CHECK(c10::holds_alternative<torch::ExpandingArray<2>>(o.padding()) && o.groups() == 1 &&
                  c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode()),
              "plex export: unexpected Conv2d options at ", path);
  const auto pad = c10::get<torch::ExpandingArray<2>>(o.padding());
  m.register_parameter("weight", Copy(c.weight), false);
  std::string bias = "None";
  if (c.bias.defined()) {
    m.register_parameter("bias", Copy(c.bias), false);
    bias = "self.bias";
  }
  const auto s = o.stride(), d = o.dilation();
  Define(m, "def forward(self, x: Tensor) -> Tensor:\n  return torch.conv2d(x, self.weight, " + bias + ", [" +
                Str(s->at(0)) + ", " + Str(s->at(1)) + "], [" + Str(pad->at(0)) + ", " + Str(pad->at(1)) + "], [" +
                Str(d->at(0)) + ", " + Str(d->at(1)) + "])\n");
  return m;
}

// eval-mode BatchNorm: the running statistics, never batch statistics
jit::Module BatchNorm2d(const std::string& path, torch::nn::BatchNorm2dImpl& bn) {
  auto m = NewModule(path);
  TORCH_CHECK(bn.options.affine() && bn.options.track_running_stats(), "plex export: unexpected BatchNorm at ", path);
  m.register_parameter("weight", Copy(bn.weight), false);
  m.register_parameter("bias", Copy(bn.bias), false);
  m.register_buffer("running_mean", Copy(bn.running_mean));
  m.register_buffer("running_var", Copy(bn.running_var));
  Define(m,
         "def forward(self, x: Tensor) -> Tensor:\n"
         "  return torch.batch_norm(x, self.weight, self.bias, self.running_mean, self.running_var, False, 0.0, " +
             Lit(bn.options.eps()) + ", False)\n");
  return m;
}

// ---- image encoder ------------------------------------------------------------------------

jit::Module BasicBlock(const std::string& path, models::BasicBlockImpl& b) {
  auto m = NewModule(path);
  m.register_module("conv1", Conv2d(path + ".conv1", *b.conv1));
  m.register_module("bn1", BatchNorm2d(path + ".bn1", *b.bn1));
  m.register_module("conv2", Conv2d(path + ".conv2", *b.conv2));
  m.register_module("bn2", BatchNorm2d(path + ".bn2", *b.bn2));
  std::string skip = "x";
  if (b.downsample) {
    m.register_module("ds_conv", Conv2d(path + ".ds_conv", *b.downsample->ptr<torch::nn::Conv2dImpl>(0)));
    // Sequential::ptr<T> cannot name BatchNorm2dImpl (its forward lives in a base class)
    auto bn = std::dynamic_pointer_cast<torch::nn::BatchNorm2dImpl>(b.downsample->ptr(1));
    TORCH_CHECK(bn, "plex export: ", path, ".downsample.1 is not a BatchNorm2d");
    m.register_module("ds_bn", BatchNorm2d(path + ".ds_bn", *bn));
    skip = "self.ds_bn.forward(self.ds_conv.forward(x))";
  }
  Define(m,
         "def forward(self, x: Tensor) -> Tensor:\n"
         "  y = torch.relu(self.bn1.forward(self.conv1.forward(x)))\n"
         "  y = self.bn2.forward(self.conv2.forward(y))\n"
         "  return torch.relu(y + " +
             skip + ")\n");
  return m;
}

jit::Module ResNet18(const std::string& path, models::ResNet18TrunkImpl& r) {
  auto m = NewModule(path);
  m.register_module("conv1", Conv2d(path + ".conv1", *r.conv1));
  m.register_module("bn1", BatchNorm2d(path + ".bn1", *r.bn1));
  std::string src =
      "def forward(self, x: Tensor) -> Tensor:\n"
      "  y = torch.relu(self.bn1.forward(self.conv1.forward(x)))\n"
      "  y = torch.max_pool2d(y, [3, 3], [2, 2], [1, 1])\n";
  torch::nn::Sequential* layers[] = {&r.layer1, &r.layer2, &r.layer3, &r.layer4};
  for (int l = 0; l < 4; ++l) {
    for (size_t i = 0; i < (*layers[l])->size(); ++i) {
      const std::string name = "layer" + Str(l + 1) + "_" + Str(static_cast<int64_t>(i));
      m.register_module(name, BasicBlock(path + "." + name, *(*layers[l])->ptr<models::BasicBlockImpl>(i)));
      src += "  y = self." + name + ".forward(y)\n";
    }
  }
  Define(m, src + "  return y\n");
  return m;
}

jit::Module Light(const std::string& path, models::LightTrunkImpl& t) {
  auto m = NewModule(path);
  m.register_module("conv1", Conv2d(path + ".conv1", *t.conv1));
  m.register_module("conv2", Conv2d(path + ".conv2", *t.conv2));
  m.register_module("conv3", Conv2d(path + ".conv3", *t.conv3));
  m.register_module("conv4", Conv2d(path + ".conv4", *t.conv4));
  Define(m,
         "def forward(self, x: Tensor) -> Tensor:\n"
         "  y = torch.relu(self.conv1.forward(x))\n"
         "  y = torch.relu(self.conv2.forward(y))\n"
         "  y = torch.relu(self.conv3.forward(y))\n"
         "  return torch.relu(self.conv4.forward(y))\n");
  return m;
}

jit::Module SpatialSoftmax(const std::string& path, models::SpatialSoftmaxImpl& s) {
  auto m = NewModule(path);
  const auto& o = s.options();
  const int64_t K = o.keypoints(), HW = o.in_h() * o.in_w();
  m.register_module("nets", Conv2d(path + ".nets", *s.nets));
  m.register_buffer("temperature", Copy(s.temperature));
  m.register_buffer("pos_x", Copy(s.pos_x));
  m.register_buffer("pos_y", Copy(s.pos_y));
  Define(m,
         "def forward(self, x: Tensor) -> Tensor:\n"
         "  N = x.size(0)\n"
         "  f = self.nets.forward(x).reshape([N * " +
             Str(K) + ", " + Str(HW) +
             "])\n"  // [N*K,H*W]
             "  att = torch.softmax(f / self.temperature, -1)\n"
             "  ex = torch.sum(self.pos_x * att, [1], True)\n"  // [N*K,1]
             "  ey = torch.sum(self.pos_y * att, [1], True)\n"
             "  return torch.cat([ex, ey], 1).view([N, " +
             Str(2 * K) + "])\n");  // [N,2K]
  return m;
}

// [N,3,S,S] 0..255 -> [N,F_cam]: centre crop (eval), / 255, trunk, spatial softmax, fc, ReLU
jit::Module Camera(const std::string& path, models::CameraEncoderImpl& cam) {
  auto m = NewModule(path);
  const int64_t S = cam.crop->options().image_size(), c = cam.crop->options().crop_size(), off = (S - c) / 2;
  if (cam.resnet) {
    m.register_module("trunk", ResNet18(path + ".trunk", *cam.resnet));
  } else {
    TORCH_CHECK(cam.light, "plex export: camera '", cam.name(), "' has no trunk");
    m.register_module("trunk", Light(path + ".trunk", *cam.light));
  }
  m.register_module("pool", SpatialSoftmax(path + ".pool", *cam.pool));
  m.register_module("fc", Linear(path + ".fc", *cam.fc));
  Define(m,
         "def forward(self, x: Tensor) -> Tensor:\n"
         "  x = x.narrow(2, " +
             Str(off) + ", " + Str(c) + ").narrow(3, " + Str(off) + ", " + Str(c) +
             ")\n"
             "  x = x.to(self.fc.weight.dtype) / 255.0\n"
             "  return torch.relu(self.fc.forward(self.pool.forward(self.trunk.forward(x))))\n");
  return m;
}

// ---- transformers -------------------------------------------------------------------------

jit::Module Attention(const std::string& path, models::SelfAttentionImpl& a, int64_t hidden, int64_t heads,
                      bool relative) {
  auto m = NewModule(path);
  const int64_t H = hidden, nh = heads, d = hidden / heads;
  m.register_module("qkv", Linear(path + ".qkv", *a.qkv));
  m.register_module("proj", Linear(path + ".proj", *a.proj));
  const std::string sqrt_d = Lit(std::sqrt(static_cast<double>(d)));
  std::string src =
      "def forward(self, x: Tensor, additive_mask: Tensor, pos_table: Tensor) -> Tensor:\n"
      "  B = x.size(0)\n"
      "  N = x.size(1)\n"
      "  qkv = self.qkv.forward(x).split(" +
      Str(H) +
      ", -1)\n"
      "  q = qkv[0].view([B, N, " +
      Str(nh) + ", " + Str(d) +
      "]).transpose(1, 2)\n"  // [B,nh,N,d]
      "  k = qkv[1].view([B, N, " +
      Str(nh) + ", " + Str(d) +
      "]).transpose(1, 2)\n"
      "  v = qkv[2].view([B, N, " +
      Str(nh) + ", " + Str(d) + "]).transpose(1, 2)\n";
  if (relative) {
    m.register_module("r_net", Linear(path + ".r_net", *a.r_net));
    m.register_parameter("r_w_bias", Copy(a.r_w_bias), false);
    m.register_parameter("r_r_bias", Copy(a.r_r_bias), false);
    // Transformer-XL terms as in gpt2.cc: content (q+u).k, position (q+v).W_R r(i-j)
    src += "  ac = torch.matmul(q + self.r_w_bias.view([1, " + Str(nh) + ", 1, " + Str(d) +
           "]), k.transpose(-1, -2))\n"
           "  r = self.r_net.forward(pos_table).view([N, " +
           Str(nh) + ", " + Str(d) +
           "]).permute([1, 2, 0])\n"
           "  bd_raw = torch.matmul(q + self.r_r_bias.view([1, " +
           Str(nh) + ", 1, " + Str(d) +
           "]), r)\n"
           "  i = torch.arange(N, device=x.device).view([N, 1])\n"
           "  j = torch.arange(N, device=x.device).view([1, N])\n"
           "  col = (N - 1 - i + j).clamp_max(N - 1).expand([B, " +
           Str(nh) +
           ", N, N])\n"
           "  s = (ac + bd_raw.gather(-1, col)) / " +
           sqrt_d + "\n";
  } else {
    src += "  s = torch.matmul(q, k.transpose(-1, -2)) / " + sqrt_d + "\n";
  }
  // causal: future scores replaced by the finite mask value, then the padding mask added
  src +=
      "  causal = torch.ones([N, N], device=x.device).tril()\n"
      "  s = s.masked_fill(causal < 0.5, " +
      Lit(models::kMaskValue) +
      ")\n"
      "  s = s + additive_mask\n"
      "  y = torch.matmul(torch.softmax(s, -1), v).transpose(1, 2).reshape([B, N, " +
      Str(H) +
      "])\n"
      "  return self.proj.forward(y)\n";
  Define(m, src);
  return m;
}

jit::Module Block(const std::string& path, models::BlockImpl& b, int64_t hidden, int64_t heads, bool relative) {
  auto m = NewModule(path);
  m.register_module("ln_1", LayerNorm(path + ".ln_1", *b.ln_1));
  m.register_module("attn", Attention(path + ".attn", *b.attn, hidden, heads, relative));
  m.register_module("ln_2", LayerNorm(path + ".ln_2", *b.ln_2));
  m.register_module("mlp_fc", Linear(path + ".mlp_fc", *b.mlp_fc));
  m.register_module("mlp_proj", Linear(path + ".mlp_proj", *b.mlp_proj));
  Define(m,
         "def forward(self, x: Tensor, additive_mask: Tensor, pos_table: Tensor) -> Tensor:\n"
         "  h = x + self.attn.forward(self.ln_1.forward(x), additive_mask, pos_table)\n"
         "  return h + self.mlp_proj.forward(torch.relu(self.mlp_fc.forward(self.ln_2.forward(h))))\n");
  return m;
}

// tokens [B,N,h], mask [B,N] (1 = real) -> [B,N,h]
jit::Module GPT2(const std::string& path, models::GPT2Impl& g) {
  auto m = NewModule(path);
  const auto& o = g.options();
  std::string src =
      "def forward(self, tokens: Tensor, mask: Tensor) -> Tensor:\n"
      "  B = tokens.size(0)\n"
      "  N = tokens.size(1)\n"
      "  additive = ((1.0 - mask.to(tokens.dtype)) * " +
      Lit(models::kMaskValue) + ").view([B, 1, 1, N])\n";
  if (o.relative()) {
    m.register_buffer("inv_freq", Copy(g.inv_freq));
    // RelativePositionTable: distances N-1 ... 0, sin block then cos block
    src +=
        "  dist = torch.arange(N - 1, -1, -1, dtype=self.inv_freq.dtype, device=tokens.device)\n"
        "  angle = torch.outer(dist, self.inv_freq)\n"
        "  pos = torch.cat([angle.sin(), angle.cos()], -1)\n";
  } else {
    src += "  pos = torch.zeros([0], device=tokens.device)\n";
  }
  src += "  x = tokens\n";
  for (size_t l = 0; l < g.blocks->size(); ++l) {
    const std::string name = "block" + Str(static_cast<int64_t>(l));
    m.register_module(
        name, Block(path + "." + name, *g.blocks->ptr<models::BlockImpl>(l), o.hidden(), o.heads(), o.relative()));
    src += "  x = self." + name + ".forward(x, additive, pos)\n";
  }
  m.register_module("ln_f", LayerNorm(path + ".ln_f", *g.ln_f));
  Define(m, src + "  return self.ln_f.forward(x)\n");
  return m;
}

// timesteps [B,T] -> [B,T,h]: absolute = window positions 0..T-1, global = episode timesteps
jit::Module Positions(const std::string& path, models::PositionTableImpl& p, int64_t max_timestep) {
  auto m = NewModule(path);
  m.register_parameter("weight", Copy(p.table->weight), false);
  const int64_t h = p.table->weight.size(1);
  if (p.kind() == models::PositionKind::kAbsolute) {
    Define(m,
           "def forward(self, timesteps: Tensor) -> Tensor:\n"
           "  B = timesteps.size(0)\n"
           "  T = timesteps.size(1)\n"
           "  pos = torch.arange(T, device=self.weight.device)\n"
           "  return torch.embedding(self.weight, pos).unsqueeze(0).expand([B, T, " +
               Str(h) + "])\n");
  } else {
    Define(m,
           "def forward(self, timesteps: Tensor) -> Tensor:\n"
           "  t = timesteps.to(" +
               Str(kInt64) +
               ")\n"
               "  if t.numel() > 0:\n"
               "    assert int(t.min()) >= 0 and int(t.max()) < " +
               Str(max_timestep) + ", 'global position encoding: timesteps must be in [0, " + Str(max_timestep) +
               ")'\n"
               "  return torch.embedding(self.weight, t)\n");
  }
  return m;
}

// forward: [..., h] -> raw [..., P]; mode: raw -> the executed action [..., a] (ActionHead::Mode)
jit::Module Head(const std::string& path, models::ActionHeadImpl& head, int64_t action_dim) {
  auto m = NewModule(path);
  std::string src = "def forward(self, x: Tensor) -> Tensor:\n  y = x\n";
  for (size_t i = 0; i < head.mlp->size(); i += 2) {
    const std::string name = "hidden" + Str(static_cast<int64_t>(i / 2));
    m.register_module(name, Linear(path + "." + name, *head.mlp->ptr<torch::nn::LinearImpl>(i)));
    src += "  y = torch.relu(self." + name + ".forward(y))\n";
  }
  m.register_module("out", Linear(path + ".out", *head.out));
  src += "  return self.out.forward(y)\n\n";
  if (head.config().kind == "gaussian") {
    src += "def mode(self, raw: Tensor) -> Tensor:\n  return raw.narrow(-1, 0, " + Str(action_dim) + ").tanh()\n";
  } else {
    src += "def mode(self, raw: Tensor) -> Tensor:\n  return raw.tanh()\n";
  }
  Define(m, src);
  return m;
}

// goal [B,h], returns [B,K,h], images [B,K,h], mask [B,K], timesteps [B,K] -> [B,K,h]
jit::Module Planner(const std::string& path, models::PlannerImpl& p, int64_t max_timestep) {
  auto m = NewModule(path);
  m.register_module("input_ln", LayerNorm(path + ".input_ln", *p.input_ln));
  m.register_module("gpt", GPT2(path + ".gpt", *p.gpt));
  std::string src =
      "def forward(self, goal: Tensor, returns: Tensor, images: Tensor, mask: Tensor, timesteps: Tensor) -> Tensor:\n"
      "  B = images.size(0)\n"
      "  K = images.size(1)\n"
      "  H = images.size(2)\n"
      "  r = returns\n"
      "  o = images\n";
  if (p.positions->table) {
    m.register_module("positions", Positions(path + ".positions", *p.positions, max_timestep));
    src +=
        "  p = self.positions.forward(timesteps)\n"
        "  r = r + p\n"
        "  o = o + p\n";
  }
  src +=
      "  steps = torch.stack([r, o], 2).reshape([B, 2 * K, H])\n"                     // R_0, o_0, R_1, ...
      "  tokens = self.input_ln.forward(torch.cat([goal.unsqueeze(1), steps], 1))\n"  // [B,1+2K,h]
      "  step_mask = mask.unsqueeze(2).expand([B, K, 2]).reshape([B, 2 * K])\n"
      "  full_mask = torch.cat([mask.new_ones([B, 1]), step_mask], 1)\n"
      "  out = self.gpt.forward(tokens, full_mask)\n"
      "  return out.narrow(1, 1, 2 * K).reshape([B, K, 2, H]).select(2, 1)\n";  // at o_t
  Define(m, src);
  return m;
}

// obs, targets, actions [B,K,h], mask, timesteps [B,K] -> raw head output [B,K,P]; windows
// longer than the executor's context C are folded into chunks of C steps (executor.cc)
jit::Module Executor(const std::string& path, models::ExecutorImpl& e, const ModelConfig& c) {
  auto m = NewModule(path);
  const int64_t K = c.planner.context, C = std::min<int64_t>(c.executor.context, K), chunks = K / C;
  const int64_t H = c.hidden, P = e.action_head->raw_dim();
  m.register_module("gpt", GPT2(path + ".gpt", *e.gpt));
  m.register_module("head", Head(path + ".head", *e.action_head, c.action_dim));
  std::string src =
      "def forward(self, obs: Tensor, targets: Tensor, actions: Tensor, mask: Tensor, timesteps: Tensor) -> Tensor:\n"
      "  B = obs.size(0)\n"
      "  n = B * " +
      Str(chunks) +
      "\n"
      "  o = obs.reshape([n, " +
      Str(C) + ", " + Str(H) +
      "])\n"
      "  f = targets.reshape([n, " +
      Str(C) + ", " + Str(H) +
      "])\n"
      "  a = actions.reshape([n, " +
      Str(C) + ", " + Str(H) +
      "])\n"
      "  m = mask.reshape([n, " +
      Str(C) + "])\n";
  if (e.positions->table) {
    m.register_module("positions", Positions(path + ".positions", *e.positions, c.executor.max_timestep));
    src += "  p = self.positions.forward(timesteps.reshape([n, " + Str(C) +
           "]))\n"
           "  o = o + p\n"
           "  a = a + p\n";
    if (c.pos_on_predicted) src += "  f = f + p\n";
  }
  src += "  tokens = torch.stack([o, f, a], 2).reshape([n, " + Str(3 * C) + ", " + Str(H) +
         "])\n"
         "  token_mask = m.unsqueeze(2).expand([n, " +
         Str(C) + ", 3]).reshape([n, " + Str(3 * C) +
         "])\n"
         "  out = self.gpt.forward(tokens, token_mask).reshape([n, " +
         Str(C) + ", 3, " + Str(H) +
         "]).select(2, 1)\n"
         "  raw = self.head.forward(out)\n"
         "  return raw.reshape([B, " +
         Str(K) + ", " + Str(P) + "])\n";
  Define(m, src);
  return m;
}

// ---- the whole policy ---------------------------------------------------------------------

bool UsesProprio(const ModelConfig& c) { return c.proprio_dim > 0 && !c.IsMasked("proprio"); }
bool UsesGoal(const ModelConfig& c) { return c.kind == "plex"; }
bool UsesTimesteps(const ModelConfig& c) {
  return c.planner.position == "global" || (c.kind == "plex" && c.executor.position == "global");
}
// the bound on episode timesteps (the smaller table when both transformers are global)
int64_t MaxTimestep(const ModelConfig& c) {
  int64_t m = c.planner.position == "global" ? c.planner.max_timestep : INT64_MAX;
  if (c.kind == "plex" && c.executor.position == "global") m = std::min<int64_t>(m, c.executor.max_timestep);
  return m;
}

// One scripted camera encoder per camera, attributes cam0, cam1, ... in config order.
void RegisterCameras(jit::Module& m, models::ObsEncoderImpl& enc, const ModelConfig& c) {
  const auto& cams = c.obs.image.cameras;
  for (size_t i = 0; i < cams.size(); ++i) {
    const std::string name = "cam" + Str(static_cast<int64_t>(i));
    m.register_module(name, Camera(name, *enc.camera(cams[i])));
  }
}

// Shared start of both policies' forward: input checks, then the window fitted to K steps
// (PadWindow: the last K steps, left-padded with zeros) as m [B,K] (mask), ts [B,K] int64,
// f<i> [B,K,F_i] per camera and, with the goal, g<i> [B,F_i]. Also defines fit_window.
std::string WindowSource(const ModelConfig& c) {
  const auto& cams = c.obs.image.cameras;
  const int64_t K = c.planner.context, S = c.obs.image.image_size, nc = cams.size();
  std::string src =
      "def fit_window(self, x: Tensor) -> Tensor:\n"
      "  T = x.size(1)\n"
      "  if T >= " +
      Str(K) +
      ":\n"
      "    return x.narrow(1, T - " +
      Str(K) + ", " + Str(K) +
      ")\n"
      "  sizes = x.size()\n"
      "  sizes[1] = " +
      Str(K) +
      " - T\n"
      "  return torch.cat([x.new_zeros(sizes), x], 1)\n\n"
      "def forward(self, images: List[Tensor], goal: List[Tensor], proprio: Tensor, mask: Tensor, "
      "timesteps: Tensor) -> Tensor:\n"
      "  assert len(images) == " +
      Str(nc) + ", 'images: expected " + Str(nc) + " camera tensor(s)'\n";
  if (UsesGoal(c)) src += "  assert len(goal) == " + Str(nc) + ", 'goal: expected " + Str(nc) + " camera tensor(s)'\n";
  src +=
      "  assert mask.dim() == 2, 'mask must be [B,T]'\n"
      "  B = mask.size(0)\n"
      "  T = mask.size(1)\n"
      "  dtype = self.cam0.fc.weight.dtype\n"
      "  m = self.fit_window(mask.to(dtype))\n";  // [B,K]
  if (UsesTimesteps(c)) {
    src +=
        "  assert timesteps.dim() == 2 and timesteps.size(0) == B and timesteps.size(1) == T, "
        "'timesteps must be [B,T] like mask (global position encoding)'\n"
        "  ts = self.fit_window(timesteps.to(" +
        Str(kInt64) + "))\n";
  } else {
    src += "  ts = torch.zeros([B, " + Str(K) + "], dtype=" + Str(kInt64) + ", device=mask.device)\n";
  }
  for (int64_t i = 0; i < nc; ++i) {
    const std::string x = "images[" + Str(i) + "]", g = "goal[" + Str(i) + "]", cam = "self.cam" + Str(i);
    src += "  assert " + x + ".dim() == 5 and " + x + ".size(0) == B and " + x + ".size(1) == T and " + x +
           ".size(2) == 3 and " + x + ".size(3) == " + Str(S) + " and " + x + ".size(4) == " + Str(S) + ", 'images[" +
           Str(i) + "] (camera " + cams[i] + ") must be [B,T,3," + Str(S) + "," + Str(S) +
           "]'\n"
           "  f" +
           Str(i) + " = " + cam + ".forward(self.fit_window(" + x + ").reshape([B * " + Str(K) + ", 3, " + Str(S) +
           ", " + Str(S) + "])).view([B, " + Str(K) + ", -1])\n";
    if (UsesGoal(c))
      src += "  assert " + g + ".dim() == 4 and " + g + ".size(0) == B and " + g + ".size(1) == 3 and " + g +
             ".size(2) == " + Str(S) + " and " + g + ".size(3) == " + Str(S) + ", 'goal[" + Str(i) + "] (camera " +
             cams[i] + ") must be [B,3," + Str(S) + "," + Str(S) +
             "]'\n"
             "  g" +
             Str(i) + " = " + cam + ".forward(" + g + ")\n";
  }
  if (UsesProprio(c))
    src += "  assert proprio.dim() == 3 and proprio.size(0) == B and proprio.size(1) == T and proprio.size(2) == " +
           Str(c.proprio_dim) + ", 'proprio must be [B,T," + Str(c.proprio_dim) +
           "]'\n"
           "  prop = self.fit_window(proprio.to(dtype))\n";  // [B,K,P]
  return src;
}

// "f0, f1, ..." (or g...)
std::string CameraList(const ModelConfig& c, const std::string& var) {
  std::string s;
  for (size_t i = 0; i < c.obs.image.cameras.size(); ++i) s += (i ? ", " : "") + var + Str(static_cast<int64_t>(i));
  return s;
}

// [h] placeholder tiled to [B,K,h]
std::string Tile(const std::string& p, const ModelConfig& c) {
  return "self." + p + ".view([1, 1, " + Str(c.hidden) + "]).expand([B, " + Str(c.planner.context) + ", " +
         Str(c.hidden) + "])";
}

jit::Module BuildPlex(models::PlexModelImpl& model) {
  const ModelConfig& c = model.config();
  const int64_t K = c.planner.context, h = c.hidden;
  auto m = NewModule("PlexPolicy");
  RegisterCameras(m, *model.obs_encoder, c);
  m.register_module("image_combiner", Linear("image_combiner", *model.image_combiner));
  if (UsesProprio(c)) m.register_module("proprio_encoder", Linear("proprio_encoder", *model.proprio_encoder));
  m.register_module("obs_token", Linear("obs_token", *model.obs_token));
  m.register_module("goal_combiner", Linear("goal_combiner", *model.goal_combiner));
  m.register_parameter("missing_proprio", Copy(model.missing_proprio), false);
  m.register_parameter("missing_action", Copy(model.missing_action), false);
  m.register_parameter("missing_return", Copy(model.missing_return), false);
  m.register_module("planner", Planner("planner", *model.planner, c.planner.max_timestep));
  m.register_module("executor", Executor("executor", *model.executor, c));

  std::string src = WindowSource(c);
  src += "  img = self.image_combiner.forward(torch.cat([" + CameraList(c, "f") + "], -1))\n";  // [B,K,h]
  src += UsesProprio(c) ? "  e_prop = self.proprio_encoder.forward(prop)\n"
                        : "  e_prop = " + Tile("missing_proprio", c) + "\n";
  // the goal pairs with the proprio placeholder (a goal image has no proprio)
  src +=
      "  obs = self.obs_token.forward(torch.cat([img, e_prop], -1))\n"  // [B,K,h]
      "  act = " +
      Tile("missing_action", c) +
      "\n"
      "  ret = " +
      Tile("missing_return", c) +
      "\n"
      "  gfeat = torch.cat([" +
      CameraList(c, "g") + ", self.missing_proprio.view([1, " + Str(h) + "]).expand([B, " + Str(h) +
      "])], -1)\n"
      "  goal_token = self.goal_combiner.forward(gfeat)\n"            // [B,h]
      "  pred = self.planner.forward(goal_token, ret, img, m, ts)\n"  // [B,K,h]
      "  raw = self.executor.forward(obs, pred, act, m, ts)\n"        // [B,K,P]
      "  return self.executor.head.mode(raw.select(1, " +
      Str(K - 1) + "))\n";  // [B,a]
  Define(m, src);
  m.eval();
  return m;
}

// DecisionTransformerImpl::RawActions on the padded window, then the last step's mode.
jit::Module BuildDt(models::DecisionTransformerImpl& model) {
  const ModelConfig& c = model.config();
  const int64_t K = c.planner.context, h = c.hidden;
  auto m = NewModule("DecisionTransformerPolicy");
  RegisterCameras(m, *model.obs_encoder, c);
  m.register_module("state_encoder", Linear("state_encoder", *model.state_encoder));
  m.register_parameter("missing_action", Copy(model.missing_action), false);
  m.register_parameter("missing_return", Copy(model.missing_return), false);
  if (model.timestep_table)
    m.register_module("positions", Positions("positions", *model.timestep_table, c.planner.max_timestep));
  m.register_module("embed_ln", LayerNorm("embed_ln", *model.embed_ln));
  m.register_module("transformer", GPT2("transformer", *model.transformer));
  m.register_module("head", Head("head", *model.action_head, c.action_dim));

  std::string src = WindowSource(c);
  src += "  feat = torch.cat([" + CameraList(c, "f") + (UsesProprio(c) ? ", prop" : "") + "], -1)\n";  // [B,K,F+P]
  src +=
      "  s = self.state_encoder.forward(feat)\n"
      "  a = " +
      Tile("missing_action", c) +
      "\n"
      "  r = " +
      Tile("missing_return", c) + "\n";
  if (model.timestep_table)  // one vector per step, shared by its three tokens
    src +=
        "  pe = self.positions.forward(ts)\n"
        "  s = s + pe\n"
        "  a = a + pe\n"
        "  r = r + pe\n";
  src += "  tokens = self.embed_ln.forward(torch.stack([r, s, a], 2).reshape([B, " + Str(3 * K) + ", " + Str(h) +
         "]))\n"
         "  token_mask = m.unsqueeze(2).expand([B, " +
         Str(K) + ", 3]).reshape([B, " + Str(3 * K) +
         "])\n"
         "  x = self.transformer.forward(tokens, token_mask).view([B, " +
         Str(K) + ", 3, " + Str(h) +
         "]).select(2, 1)\n"  // [B,K,h] at s_t
         "  raw = self.head.forward(x)\n"
         "  return self.head.mode(raw.select(1, " +
         Str(K - 1) + "))\n";
  Define(m, src);
  m.eval();
  return m;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

void CheckExportable(const ModelConfig& c) {
  auto refuse = [](const std::string& what) {
    throw UserError("plex export: " + what + " is not supported by the TorchScript exporter");
  };
  if (c.kind != "plex" && c.kind != "dt") refuse("model kind '" + c.kind + "' (supported: plex | dt)");
  if (c.obs.kind != "image") refuse("obs.kind '" + c.obs.kind + "' (supported: image)");
  if (c.obs.image.trunk != "light" && c.obs.image.trunk != "resnet18")
    refuse("obs.image.trunk '" + c.obs.image.trunk + "' (supported: light | resnet18)");
  if (c.action_head.kind != "deterministic" && c.action_head.kind != "gaussian")
    refuse("action_head.kind '" + c.action_head.kind + "' (supported: deterministic | gaussian)");
  if (c.condition_on_returns) refuse("condition_on_returns: true (return-conditioned policies)");
  if (!c.IsMasked("action")) refuse("unmasked actions (masked must contain 'action')");
  const int64_t K = c.planner.context, C = std::min<int64_t>(c.executor.context, K);
  if (c.kind == "plex" && K % C != 0)
    refuse("planner.context " + Str(K) + " with executor.context " + Str(c.executor.context) +
           " (the planner window must be a multiple of the executor's)");
}

std::string DescribeSignature(const ModelConfig& c) {
  const std::string S = Str(c.obs.image.image_size), K = Str(c.planner.context);
  std::ostringstream o;
  o << kSignature << "\n"
    << "  images     List[Tensor] of " << c.obs.image.cameras.size() << " (cameras: " << Join(c.obs.image.cameras)
    << "), each [B,T,3," << S << "," << S << "] uint8 or float 0..255\n"
    << "  goal       "
    << (UsesGoal(c)
            ? "List[Tensor] of " + Str(c.obs.image.cameras.size()) + ", each [B,3," + S + "," + S + "] goal image"
            : std::string("unused (kind ") + c.kind + "): pass an empty list")
    << "\n"
    << "  proprio    "
    << (UsesProprio(c) ? "[B,T," + Str(c.proprio_dim) + "] float"
                       : std::string("unused (masked): pass an empty tensor"))
    << "\n"
    << "  mask       [B,T] 1 = real step, 0 = left padding\n"
    << "  timesteps  "
    << (UsesTimesteps(c) ? std::string("[B,T] int64 episode timesteps, each < ") + Str(MaxTimestep(c))
                         : std::string("unused (no global position encoding): pass an empty tensor"))
    << "\n"
    << "  returns    [B," << c.action_dim << "] action of the last step (T is free; windows keep their last " << K
    << " steps, shorter ones are left-padded)\n";
  return o.str();
}

void ExportTorchScript(const models::PolicyImpl& policy, const std::string& out_path) {
  const ModelConfig& c = policy.config();
  CheckExportable(c);
  torch::NoGradGuard no_grad;
  // only read: the builders take modules by non-const reference for their holders' accessors
  auto& model = const_cast<models::PolicyImpl&>(policy);
  jit::Module module;
  if (auto* plex = dynamic_cast<models::PlexModelImpl*>(&model)) {
    module = BuildPlex(*plex);
  } else if (auto* dt = dynamic_cast<models::DecisionTransformerImpl*>(&model)) {
    module = BuildDt(*dt);
  } else {
    TORCH_CHECK(false, "plex export: config kind '", c.kind, "' does not match the policy's class");
  }

  nlohmann::json meta = {{"format", kFormat},
                         {"library", LibraryVersion()},
                         {"kind", c.kind},
                         {"signature", kSignature},
                         {"description", DescribeSignature(c)},
                         {"cameras", c.obs.image.cameras},
                         {"image_size", c.obs.image.image_size},
                         {"context", c.planner.context},
                         {"proprio_dim", c.proprio_dim},
                         {"uses_goal", UsesGoal(c)},
                         {"uses_proprio", UsesProprio(c)},
                         {"uses_timesteps", UsesTimesteps(c)},
                         {"max_timestep", UsesTimesteps(c) ? nlohmann::json(MaxTimestep(c)) : nlohmann::json(nullptr)},
                         {"action_dim", c.action_dim},
                         {"planner_position", c.planner.position},
                         {"executor_position", c.executor.position},
                         {"action_head", c.action_head.kind},
                         {"trunk", c.obs.image.trunk}};
  jit::ExtraFilesMap extra{{kConfigExtra, checkpoint::ModelConfigFileText(c)}, {kMetaExtra, meta.dump(2) + "\n"}};
  WriteAtomically(out_path, [&](const std::string& tmp) {
    try {
      module.save(tmp, extra);
    } catch (const c10::Error& e) {
      throw UserError(out_path + ": cannot write the TorchScript file: " + e.what_without_backtrace());
    }
  });
}

}  // namespace plex::exporting
