#include "plex/models/packed_convs.h"

#include <atomic>

namespace plex::models {
namespace {

std::atomic<bool> g_packed{true};

bool WantsGrad(const torch::Tensor& t) { return t.defined() && t.requires_grad(); }

// the conv's explicit padding, or null for the string modes ("same", "valid")
const torch::ExpandingArray<2>* Padding(const torch::nn::Conv2dImpl& c) {
  return c10::get_if<torch::ExpandingArray<2>>(&c.options.padding());
}

bool Plain(const torch::nn::Conv2dImpl& c) {
  const auto& o = c.options;
  const bool unit_dilation = (*o.dilation())[0] == 1 && (*o.dilation())[1] == 1;
  return o.groups() == 1 && unit_dilation && c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode()) &&
         Padding(c) != nullptr;
}

}  // namespace

void SetPackedInference(bool on) { g_packed.store(on); }
bool PackedInference() { return g_packed.load(); }

bool PackedConvs::Usable(const torch::Tensor& x, const std::vector<ConvBn>& layers) {
  if (!g_packed.load() || !at::hasMKLDNN() || layers.empty()) return false;
  if (!x.is_cpu() || x.scalar_type() != torch::kFloat || x.dim() != 4 || x.numel() == 0) return false;
  const bool grad = torch::GradMode::is_enabled();
  if (grad && x.requires_grad()) return false;
  for (const ConvBn& l : layers) {
    const auto& c = *l.conv;
    if (!c.weight.is_cpu() || c.weight.scalar_type() != torch::kFloat || !Plain(c)) return false;
    if (grad && (WantsGrad(c.weight) || WantsGrad(c.bias))) return false;
    if (l.bn) {
      const auto& bn = *l.bn;
      // training-mode BatchNorm normalises with the batch's statistics (and updates them)
      if (bn.is_training() || !bn.running_mean.defined() || !bn.running_var.defined()) return false;
      if (grad && (WantsGrad(bn.weight) || WantsGrad(bn.bias))) return false;
    }
  }
  return true;
}

std::vector<PackedConvs::Key> PackedConvs::Keys(const std::vector<ConvBn>& layers) {
  std::vector<Key> k;
  auto add = [&](const torch::Tensor& t) {
    if (t.defined())
      k.push_back({t.unsafeGetTensorImpl(), t.data_ptr(), t._version()});
    else
      k.push_back({nullptr, nullptr, 0});
  };
  for (const ConvBn& l : layers) {
    add(l.conv->weight);
    add(l.conv->bias);
    if (l.bn) {
      for (const torch::Tensor* t : {&l.bn->weight, &l.bn->bias, &l.bn->running_mean, &l.bn->running_var}) add(*t);
    }
  }
  return k;
}

std::shared_ptr<const PackedConvs::Snapshot> PackedConvs::Get(const std::vector<ConvBn>& layers) {
  auto keys = Keys(layers);
  std::lock_guard<std::mutex> lock(mutex_);
  if (snapshot_ && keys == keys_) return snapshot_;
  torch::NoGradGuard no_grad;
  auto s = std::make_shared<Snapshot>();
  for (const ConvBn& l : layers) {
    const auto& c = *l.conv;
    auto w = c.weight.detach();                                                            // [O,I,kh,kw]
    auto b = c.bias.defined() ? c.bias.detach() : torch::zeros({w.size(0)}, w.options());  // [O]
    if (l.bn) {
      // eval BatchNorm: y = (z - mean) / sqrt(var + eps) * gamma + beta, folded into z = w x + b
      const auto& bn = *l.bn;
      auto scale = (bn.running_var.detach() + bn.options.eps()).rsqrt();  // [O]
      if (bn.weight.defined()) scale = scale * bn.weight.detach();
      w = w * scale.view({-1, 1, 1, 1});
      b = (b - bn.running_mean.detach()) * scale;
      if (bn.bias.defined()) b = b + bn.bias.detach();
    }
    const auto stride = c10::IntArrayRef(c.options.stride()).vec();
    const auto pad = c10::IntArrayRef(*Padding(c)).vec();
    s->weight.push_back(at::mkldnn_reorder_conv2d_weight(w.contiguous().to_mkldnn(), pad, stride, {1, 1}, 1));
    s->bias.push_back(b.contiguous());
    s->stride.push_back(stride);
    s->padding.push_back(pad);
  }
  keys_ = std::move(keys);
  snapshot_ = std::move(s);
  return snapshot_;
}

torch::Tensor PackedConvs::Apply(const Snapshot& s, size_t i, const torch::Tensor& x) {
  return at::mkldnn_convolution(x, s.weight[i], s.bias[i], s.padding[i], s.stride[i], {1, 1}, 1);
}

}  // namespace plex::models
