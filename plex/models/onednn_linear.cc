#include "plex/models/onednn_linear.h"

namespace plex::models {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

// a [M,K] dense, b [N,K] dense -> a b^T [M,N] dense, by oneDNN (autograd is off inside a Function)
torch::Tensor InnerProduct(const torch::Tensor& a, const torch::Tensor& b, const torch::Tensor& bias = {}) {
  return at::mkldnn_linear(a.contiguous().to_mkldnn(), b.contiguous(),
                           bias.defined() ? c10::optional<torch::Tensor>(bias) : c10::nullopt)
      .to_dense();
}

class OnednnLinearFn : public torch::autograd::Function<OnednnLinearFn> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias) {
    auto x2 = x.reshape({-1, x.size(-1)});  // [M,K]
    ctx->save_for_backward({x2, weight});
    auto sizes = x.sizes().vec();
    sizes.back() = weight.size(0);
    return InnerProduct(x2, weight, bias).view(sizes);  // [...,N]
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x2 = saved[0], &weight = saved[1];
    auto g = grads[0].reshape({-1, weight.size(0)});  // [M,N]
    torch::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0)) {
      auto sizes = grads[0].sizes().vec();
      sizes.back() = weight.size(1);
      gx = InnerProduct(g, weight.t()).view(sizes);  // [M,N] x [N,K] -> [...,K]
    }
    if (ctx->needs_input_grad(1)) gw = InnerProduct(g.t(), x2.t());  // [N,M] x [M,K] -> [N,K]
    if (ctx->needs_input_grad(2)) gb = g.sum(0);                     // [N]
    return {gx, gw, gb};
  }
};

}  // namespace

torch::Tensor OnednnLinear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  // below ~4M multiply-adds (deployment's single rows, the CPU model's width 64) the BLAS call
  // is cheaper than oneDNN's layout conversions (measured at M = 1, 61, 88, 352)
  const int64_t K = weight.size(1), rows = K > 0 ? x.numel() / K : 0;
  const bool onednn = at::hasMKLDNN() && x.device().is_cpu() && x.scalar_type() == torch::kFloat &&
                      weight.scalar_type() == torch::kFloat && rows * K * weight.size(0) >= (int64_t(1) << 22);
  if (!onednn) return torch::nn::functional::linear(x, weight, bias);
  // a Function cannot take an undefined tensor: no bias is a zero bias (adding 0 changes no value)
  return OnednnLinearFn::apply(x, weight, bias.defined() ? bias : torch::zeros({weight.size(0)}, weight.options()));
}

}  // namespace plex::models
