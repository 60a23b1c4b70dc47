// Observation encoders: per-camera image encoder (robomimic VisualCore layout) and the
// low-dim alternative, turning one time step's observation into a feature vector [N, F].
// Time folding is the caller's job: reshape [B,T,...] to [B*T,...] before calling.
//
// Camera encoder pipeline: crop 84 -> 76 (random offsets 0..7 in training, centre in eval)
// -> pixels / 255 -> ResNet-18 trunk [512,3,3] -> spatial softmax (32 keypoints) ->
// Linear(64, 64) -> ReLU. A TorchScript trunk (e.g. a frozen R3M) replaces everything after
// the crop: its output is the camera feature.
//
// Parameter names (the golden data covers only the spatial softmax, so these follow the
// upstream modules rather than a checked reference state_dict):
//   cameras.<cam>.trunk.conv1 / bn1 / layerL.B.{conv1,bn1,conv2,bn2,downsample.{0,1}}
//       torchvision resnet18 names, minus avgpool and fc (robomimic wraps the same modules
//       in an nn.Sequential, so its keys use indices 0, 1, 4..7 instead of the names)
//   cameras.<cam>.pool.nets (1x1 conv), buffers pos_x, pos_y, temperature: robomimic
//       SpatialSoftmax names, as in the golden file spatial_softmax.pt
//   cameras.<cam>.fc  Linear(2*keypoints, feature_dim), followed by ReLU
//   cameras.<cam>.crop has no parameters; its generator is not part of the state_dict
//   mlp.{0,2,...}     lowdim MLP Linears (the ReLU modules sit at the odd indices)
#pragma once

#include <torch/script.h>
#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "plex/models/config.h"
#include "plex/models/packed_convs.h"

namespace plex::models {

// ---- crop --------------------------------------------------------------------------------

struct CropRandomizerOptions {
  CropRandomizerOptions(int64_t image_size, int64_t crop_size) : image_size_(image_size), crop_size_(crop_size) {}
  TORCH_ARG(int64_t, image_size);  // input H = W
  TORCH_ARG(int64_t, crop_size);   // output H = W
  TORCH_ARG(uint64_t, seed) = 0;   // seeds the module's own generator
};

// Crops x [N,C,H,W] at per-image offsets [N,2] int64 (row, column of the top-left corner;
// on any device, each in [0, H - crop] x [0, W - crop]) to [N,C,crop,crop] with two gathers;
// differentiable in x, any dtype.
torch::Tensor CropAt(const torch::Tensor& x, const torch::Tensor& offsets, int64_t crop);

// Training: each image gets its own offsets floor(U * (H - crop)), U ~ [0,1) from the
// module's generator, i.e. 0..7 for 84 -> 76 as in robomimic (offset 8 never occurs).
// Eval: centre crop at (H - crop) / 2. The reference crops at random in eval too, which
// makes deployment stochastic; we fix that on purpose.
class CropRandomizerImpl : public torch::nn::Module {
 public:
  explicit CropRandomizerImpl(const CropRandomizerOptions& o);
  torch::Tensor forward(const torch::Tensor& x);  // [N,C,H,W] -> [N,C,crop,crop]

  // The crop generator (CPU), e.g. to save or restore its state with a checkpoint.
  torch::Generator& generator() { return gen_; }
  const CropRandomizerOptions& options() const { return o_; }

 private:
  CropRandomizerOptions o_;
  torch::Generator gen_;
};
TORCH_MODULE(CropRandomizer);

// ---- trunks ------------------------------------------------------------------------------

// torchvision BasicBlock: conv3x3(stride)-BN-ReLU-conv3x3-BN, plus the (optionally
// downsampled) input, then ReLU.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};  // conv1x1 + BN; null when shapes match
};
TORCH_MODULE(BasicBlock);

// torchvision resnet18 without avgpool and fc, from scratch with torchvision's init
// (conv kaiming_normal fan_out/relu, BN weight 1 bias 0). 11,176,512 parameters.
class ResNet18TrunkImpl : public torch::nn::Module {
 public:
  ResNet18TrunkImpl();
  torch::Tensor forward(const torch::Tensor& x);  // [N,3,S,S] -> [N,512,s,s] (76 -> 3)

  static constexpr int64_t kOutChannels = 512;
  static int64_t OutputSize(int64_t in_size);  // s for an S x S input

  // Whether forward(x) takes the packed oneDNN inference path (packed_convs.h).
  bool Packed(const torch::Tensor& x) { return PackedConvs::Usable(x, Layers()); }

  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};

 private:
  std::vector<ConvBn> Layers();  // conv1, then per block conv1, conv2[, downsample], in forward's order
  PackedConvs packed_;
};
TORCH_MODULE(ResNet18Trunk);

// Small CPU-sized trunk: conv1..conv4, 3x3, padding 1, strides 2,2,2,1, ReLU after each, no
// BN, default torch init. 76 -> 10.
class LightTrunkImpl : public torch::nn::Module {
 public:
  explicit LightTrunkImpl(int64_t channels, int64_t in_channels = 3);
  torch::Tensor forward(const torch::Tensor& x);  // [N,3,S,S] -> [N,channels,s,s]

  int64_t out_channels() const { return channels_; }
  static int64_t OutputSize(int64_t in_size);

  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr};

 private:
  std::vector<ConvBn> Layers() { return {{conv1.get()}, {conv2.get()}, {conv3.get()}, {conv4.get()}}; }
  int64_t channels_;
  PackedConvs packed_;
};
TORCH_MODULE(LightTrunk);

// ---- spatial softmax ---------------------------------------------------------------------

struct SpatialSoftmaxOptions {
  SpatialSoftmaxOptions(int64_t in_channels, int64_t in_h, int64_t in_w, int64_t keypoints)
      : in_channels_(in_channels), in_h_(in_h), in_w_(in_w), keypoints_(keypoints) {}
  TORCH_ARG(int64_t, in_channels);
  TORCH_ARG(int64_t, in_h);
  TORCH_ARG(int64_t, in_w);
  TORCH_ARG(int64_t, keypoints);
};

// robomimic SpatialSoftmax (fixed temperature 1, no variance output, no keypoint noise):
// 1x1 conv to K maps, softmax over the H*W cells of each map, expected (x, y) under the
// grid pos_x = linspace(-1,1,W) along the width, pos_y = linspace(-1,1,H) along the height,
// cells flattened row-major (index h*W + w).
class SpatialSoftmaxImpl : public torch::nn::Module {
 public:
  explicit SpatialSoftmaxImpl(const SpatialSoftmaxOptions& o);
  torch::Tensor forward(const torch::Tensor& x);    // [N,C,H,W] -> [N,2K] (x0,y0,x1,y1,...)
  torch::Tensor Keypoints(const torch::Tensor& x);  // [N,C,H,W] -> [N,K,2] in (x, y) order

  const SpatialSoftmaxOptions& options() const { return o_; }

  torch::nn::Conv2d nets{nullptr};  // 1x1, C -> K, with bias
  torch::Tensor temperature;        // buffer [1] = 1
  torch::Tensor pos_x, pos_y;       // buffers [1, H*W]

 private:
  SpatialSoftmaxOptions o_;
};
TORCH_MODULE(SpatialSoftmax);

// ---- one camera --------------------------------------------------------------------------

// Input [N,3,image_size,image_size], uint8 or floating point; either way the values are
// taken as 0..255 pixels and divided by 255 (no mean/std normalisation, as in the
// reference). Output [N, output_dim()].
//
// trunk = torchscript: torch::jit::load(torchscript_path) gets the crop as [N,3,c,c] float
// in [0,1] and must return [N,D]; that is the camera feature (no spatial softmax, no fc).
// The scripted module is frozen: it stays in eval mode, runs under NoGradGuard and its
// parameters are not registered here, so parameters() and the optimiser never see them.
// to(device) moves it along with the rest.
class CameraEncoderImpl : public torch::nn::Module {
 public:
  // `name` only labels error messages; `seed` seeds the crop generator.
  CameraEncoderImpl(const ImageEncoderConfig& cfg, uint64_t seed, std::string name = "camera");
  torch::Tensor forward(const torch::Tensor& images);  // [N,3,S,S] -> [N,output_dim()]

  int64_t output_dim() const { return output_dim_; }
  bool is_torchscript() const { return scripted_; }
  const std::string& name() const { return name_; }

  void to(torch::Device device, torch::Dtype dtype, bool non_blocking = false) override;
  void to(torch::Dtype dtype, bool non_blocking = false) override;
  void to(torch::Device device, bool non_blocking = false) override;

  CropRandomizer crop{nullptr};
  ResNet18Trunk resnet{nullptr};  // registered as "trunk" when trunk = resnet18
  LightTrunk light{nullptr};      // registered as "trunk" when trunk = light
  SpatialSoftmax pool{nullptr};   // null for torchscript
  torch::nn::Linear fc{nullptr};  // null for torchscript; the only layer 'fc' tuning trains

 private:
  torch::Tensor RunScript(const torch::Tensor& pixels);  // [N,3,c,c] -> [N,D]

  ImageEncoderConfig cfg_;
  std::string name_;
  int64_t output_dim_ = 0;
  bool scripted_ = false;
  torch::jit::Module script_;
  torch::Device script_device_{torch::kCPU};
};
TORCH_MODULE(CameraEncoder);

// ---- whole observation -------------------------------------------------------------------

// kind = image: one CameraEncoder per camera (weights not shared), features concatenated in
// cfg.image.cameras order; obs[cam] is [N,3,S,S]. kind = lowdim: obs["state"] [N, lowdim_dim]
// through the identity (F = lowdim_dim, no parameters) or an MLP (Linear + ReLU per
// lowdim_hidden entry, F = last entry).
//
// Crop generators are seeded from `seed` and the camera index. Parameter init draws from
// the global torch generator (the model builder seeds it), like every other torch module.
class ObsEncoderImpl : public torch::nn::Module {
 public:
  ObsEncoderImpl(const ObsEncoderConfig& cfg, uint64_t seed);
  torch::Tensor forward(const std::map<std::string, torch::Tensor>& obs);  // [N,F]

  int64_t feature_dim() const { return feature_dim_; }
  // What tune.image_encoder = fc keeps trainable: every camera's final Linear (none for a
  // torchscript camera); lowdim mlp: its last Linear; identity: nothing.
  std::vector<torch::Tensor> fc_parameters() const;
  const ObsEncoderConfig& config() const { return cfg_; }
  // The encoder of one camera, by name (throws naming the known cameras if absent).
  CameraEncoder camera(const std::string& name) const;

  torch::nn::ModuleDict cameras{nullptr};  // kind = image, keyed by camera name
  torch::nn::Sequential mlp{nullptr};      // kind = lowdim, lowdim_encoder = mlp

 private:
  ObsEncoderConfig cfg_;
  int64_t feature_dim_ = 0;
  std::vector<CameraEncoder> ordered_;  // cfg.image.cameras order
  torch::nn::Linear mlp_last_{nullptr};
};
TORCH_MODULE(ObsEncoder);

}  // namespace plex::models
