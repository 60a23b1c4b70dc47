#include "plex/models/onednn_linear.h"

namespace plex::models {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

// forward: x [M,K] converted to oneDNN once and kept for the weight gradient (only when the
// weight trains: a frozen layer, FT's executor, keeps no activations); backward: oneDNN's
// own backward-data and backward-weights primitives on the forward weight, so neither the
// weight nor the activations are transposed and copied (15-20% off the backward at the
// planner's shapes)
class OnednnLinearFn : public torch::autograd::Function<OnednnLinearFn> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias) {
    auto xm = x.reshape({-1, x.size(-1)}).contiguous().to_mkldnn();  // [M,K] oneDNN
    if (weight.requires_grad()) ctx->saved_data["x"] = xm;
    ctx->save_for_backward({weight});
    auto sizes = x.sizes().vec();
    sizes.back() = weight.size(0);
    return at::mkldnn_linear(xm, weight.contiguous(), bias).to_dense().view(sizes);  // [...,N]
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    const auto weight = ctx->get_saved_variables()[0].contiguous();  // [N,K]
    auto g = grads[0].reshape({-1, weight.size(0)}).contiguous();    // [M,N]
    const int64_t M = g.size(0), K = weight.size(1);
    auto gm = g.to_mkldnn();
    torch::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0)) {
      auto sizes = grads[0].sizes().vec();
      sizes.back() = K;
      gx = at::mkldnn_linear_backward_input({M, K}, gm, weight).to_dense().view(sizes);  // [...,K]
    }
    if (ctx->needs_input_grad(1)) {
      const auto xm = ctx->saved_data.at("x").toTensor();                           // [M,K] oneDNN
      gw = std::get<0>(at::mkldnn_linear_backward_weights(gm, xm, weight, false));  // [N,K]
    }
    if (ctx->needs_input_grad(2)) gb = g.sum(0);  // [N]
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
