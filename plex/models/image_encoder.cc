#include "plex/models/image_encoder.h"

#include <ATen/CPUGeneratorImpl.h>

#include <set>
#include <sstream>
#include <utility>

#include "plex/core/hash.h"

namespace plex::models {
namespace {

int64_t ConvOut(int64_t in, int64_t kernel, int64_t stride, int64_t pad) {
  return (in + 2 * pad - kernel) / stride + 1;
}

torch::nn::Conv2dOptions Conv(int64_t in, int64_t out, int64_t k, int64_t stride, int64_t pad, bool bias) {
  return torch::nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(bias);
}

// splitmix64: decorrelated per-camera crop seeds from one model seed.
uint64_t MixSeed(uint64_t seed, uint64_t index) { return SplitMix64(seed + 0x9E3779B97F4A7C15ULL * index); }

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

// ---- crop --------------------------------------------------------------------------------

torch::Tensor CropAt(const torch::Tensor& x, const torch::Tensor& offsets, int64_t crop) {
  TORCH_CHECK(x.dim() == 4, "CropAt: expected images [N,C,H,W], got ", x.sizes());
  const int64_t N = x.size(0), C = x.size(1), W = x.size(3);
  TORCH_CHECK(offsets.dim() == 2 && offsets.size(0) == N && offsets.size(1) == 2, "CropAt: expected offsets [", N,
              ",2], got ", offsets.sizes());
  TORCH_CHECK(crop >= 1 && crop <= x.size(2) && crop <= W, "CropAt: crop ", crop, " does not fit images ", x.sizes());
  auto off = offsets.to(x.device(), torch::kLong);                                 // [N,2]
  auto ar = torch::arange(crop, off.options());                                    // [c]
  auto rows = off.select(1, 0).unsqueeze(1) + ar;                                  // [N,c]
  auto cols = off.select(1, 1).unsqueeze(1) + ar;                                  // [N,c]
  auto by_row = x.gather(2, rows.view({N, 1, crop, 1}).expand({N, C, crop, W}));   // [N,C,c,W]
  return by_row.gather(3, cols.view({N, 1, 1, crop}).expand({N, C, crop, crop}));  // [N,C,c,c]
}

CropRandomizerImpl::CropRandomizerImpl(const CropRandomizerOptions& o)
    : o_(o), gen_(at::make_generator<at::CPUGeneratorImpl>(o.seed())) {
  TORCH_CHECK(o.crop_size() >= 1 && o.crop_size() <= o.image_size(), "CropRandomizer: crop ", o.crop_size(),
              " must be in [1, image_size=", o.image_size(), "]");
}

torch::Tensor CropRandomizerImpl::forward(const torch::Tensor& x) {
  const int64_t S = o_.image_size(), c = o_.crop_size();
  TORCH_CHECK(x.dim() == 4 && x.size(2) == S && x.size(3) == S, "CropRandomizer: expected images [N,C,", S, ",", S,
              "], got ", x.sizes());
  if (!is_training()) {
    // centre crop; the reference crops at random here too (a bug we do not copy)
    const int64_t o = (S - c) / 2;
    return x.narrow(2, o, c).narrow(3, o, c);  // [N,C,c,c]
  }
  const int64_t N = x.size(0);
  // drawn on CPU from our own generator (row offsets for all images, then columns, as the
  // reference does), so the stream does not depend on the device or on other torch users
  auto u = torch::rand({2, N}, gen_, torch::TensorOptions().dtype(torch::kFloat));  // [2,N]
  auto offsets = (u * static_cast<double>(S - c)).floor().to(torch::kLong).t();     // [N,2]
  return CropAt(x, offsets, c);                                                     // [N,C,c,c]
}

// ---- trunks ------------------------------------------------------------------------------

BasicBlockImpl::BasicBlockImpl(int64_t in, int64_t out, int64_t stride) {
  conv1 = register_module("conv1", torch::nn::Conv2d(Conv(in, out, 3, stride, 1, false)));
  bn1 = register_module("bn1", torch::nn::BatchNorm2d(out));
  conv2 = register_module("conv2", torch::nn::Conv2d(Conv(out, out, 3, 1, 1, false)));
  bn2 = register_module("bn2", torch::nn::BatchNorm2d(out));
  if (stride != 1 || in != out) {
    downsample = register_module(
        "downsample",
        torch::nn::Sequential(torch::nn::Conv2d(Conv(in, out, 1, stride, 0, false)), torch::nn::BatchNorm2d(out)));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  auto y = torch::relu(bn1(conv1(x)));  // [N,out,h',w']
  y = bn2(conv2(y));                    // [N,out,h',w']
  return torch::relu(y + (downsample ? downsample->forward(x) : x));
}

ResNet18TrunkImpl::ResNet18TrunkImpl() {
  conv1 = register_module("conv1", torch::nn::Conv2d(Conv(3, 64, 7, 2, 3, false)));
  bn1 = register_module("bn1", torch::nn::BatchNorm2d(64));
  auto layer = [](int64_t in, int64_t out, int64_t stride) {
    return torch::nn::Sequential(BasicBlock(in, out, stride), BasicBlock(out, out, 1));
  };
  layer1 = register_module("layer1", layer(64, 64, 1));
  layer2 = register_module("layer2", layer(64, 128, 2));
  layer3 = register_module("layer3", layer(128, 256, 2));
  layer4 = register_module("layer4", layer(256, 512, 2));
  // torchvision's init (BN modules already start at weight 1, bias 0)
  for (auto& m : modules(/*include_self=*/false))
    if (auto* conv = m->as<torch::nn::Conv2d>())
      torch::nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
}

int64_t ResNet18TrunkImpl::OutputSize(int64_t s) {
  s = ConvOut(s, 7, 2, 3);                              // conv1
  s = ConvOut(s, 3, 2, 1);                              // maxpool
  for (int i = 0; i < 3; ++i) s = ConvOut(s, 3, 2, 1);  // layer2..4 (stride-2 conv3x3)
  return s;
}

std::vector<ConvBn> ResNet18TrunkImpl::Layers() {
  std::vector<ConvBn> l{{conv1.get(), bn1.get()}};
  for (torch::nn::Sequential layer : {layer1, layer2, layer3, layer4}) {
    for (size_t i = 0; i < layer->size(); ++i) {
      auto& b = *layer[i]->as<BasicBlockImpl>();
      l.push_back({b.conv1.get(), b.bn1.get()});
      l.push_back({b.conv2.get(), b.bn2.get()});
      if (b.downsample)
        l.push_back({b.downsample[0]->as<torch::nn::Conv2dImpl>(), b.downsample[1]->as<torch::nn::BatchNorm2dImpl>()});
    }
  }
  return l;
}

torch::Tensor ResNet18TrunkImpl::forward(const torch::Tensor& x) {
  const auto layers = Layers();
  if (PackedConvs::Usable(x, layers)) {
    // the same net on oneDNN tensors, BatchNorm folded (packed_convs.h)
    auto s = packed_.Get(layers);
    size_t i = 0;
    auto y = torch::relu(PackedConvs::Apply(*s, i++, x.contiguous().to_mkldnn()));  // [N,64,S/2,S/2]
    y = torch::max_pool2d(y, /*kernel=*/3, /*stride=*/2, /*pad=*/1);                // [N,64,S/4,S/4]
    for (torch::nn::Sequential layer : {layer1, layer2, layer3, layer4}) {
      for (size_t b = 0; b < layer->size(); ++b) {
        const bool down = static_cast<bool>(layer[b]->as<BasicBlockImpl>()->downsample);
        auto z = torch::relu(PackedConvs::Apply(*s, i++, y));  // [N,out,h',w']
        z = PackedConvs::Apply(*s, i++, z);                    // [N,out,h',w']
        y = torch::relu(z + (down ? PackedConvs::Apply(*s, i++, y) : y));
      }
    }
    return y.to_dense();  // [N,512,S/32,S/32]
  }
  auto y = torch::relu(bn1(conv1(x)));                              // [N,64,S/2,S/2]
  y = torch::max_pool2d(y, /*kernel=*/3, /*stride=*/2, /*pad=*/1);  // [N,64,S/4,S/4]
  y = layer1->forward(y);                                           // [N,64,S/4,S/4]
  y = layer2->forward(y);                                           // [N,128,S/8,S/8]
  y = layer3->forward(y);                                           // [N,256,S/16,S/16]
  return layer4->forward(y);                                        // [N,512,S/32,S/32]
}

LightTrunkImpl::LightTrunkImpl(int64_t channels, int64_t in_channels) : channels_(channels) {
  TORCH_CHECK(channels >= 1, "LightTrunk: channels must be >= 1, got ", channels);
  conv1 = register_module("conv1", torch::nn::Conv2d(Conv(in_channels, channels, 3, 2, 1, true)));
  conv2 = register_module("conv2", torch::nn::Conv2d(Conv(channels, channels, 3, 2, 1, true)));
  conv3 = register_module("conv3", torch::nn::Conv2d(Conv(channels, channels, 3, 2, 1, true)));
  conv4 = register_module("conv4", torch::nn::Conv2d(Conv(channels, channels, 3, 1, 1, true)));
}

int64_t LightTrunkImpl::OutputSize(int64_t s) {
  for (int64_t stride : {2, 2, 2, 1}) s = ConvOut(s, 3, stride, 1);
  return s;
}

torch::Tensor LightTrunkImpl::forward(const torch::Tensor& x) {
  const auto layers = Layers();
  if (PackedConvs::Usable(x, layers)) {
    auto s = packed_.Get(layers);
    auto y = x.contiguous().to_mkldnn();
    for (size_t i = 0; i < layers.size(); ++i) y = torch::relu(PackedConvs::Apply(*s, i, y));
    return y.to_dense();  // [N,C',S/8,S/8]
  }
  auto y = torch::relu(conv1(x));  // [N,C',S/2,S/2]
  y = torch::relu(conv2(y));       // [N,C',S/4,S/4]
  y = torch::relu(conv3(y));       // [N,C',S/8,S/8]
  return torch::relu(conv4(y));    // [N,C',S/8,S/8]
}

// ---- spatial softmax ---------------------------------------------------------------------

SpatialSoftmaxImpl::SpatialSoftmaxImpl(const SpatialSoftmaxOptions& o) : o_(o) {
  const int64_t H = o.in_h(), W = o.in_w();
  TORCH_CHECK(o.in_channels() >= 1 && H >= 1 && W >= 1 && o.keypoints() >= 1,
              "SpatialSoftmax: bad shape [C=", o.in_channels(), ",H=", H, ",W=", W, "] or keypoints ", o.keypoints());
  nets = register_module("nets", torch::nn::Conv2d(torch::nn::Conv2dOptions(o.in_channels(), o.keypoints(), 1)));
  temperature = register_buffer("temperature", torch::ones({1}));
  // np.meshgrid(linspace(-1,1,W), linspace(-1,1,H)) in float64, then cast (as robomimic)
  auto dbl = torch::TensorOptions().dtype(torch::kDouble);
  auto gx = torch::linspace(-1.0, 1.0, W, dbl).view({1, W}).expand({H, W});    // [H,W]
  auto gy = torch::linspace(-1.0, 1.0, H, dbl).view({H, 1}).expand({H, W});    // [H,W]
  pos_x = register_buffer("pos_x", gx.reshape({1, H * W}).to(torch::kFloat));  // [1,H*W]
  pos_y = register_buffer("pos_y", gy.reshape({1, H * W}).to(torch::kFloat));  // [1,H*W]
}

torch::Tensor SpatialSoftmaxImpl::Keypoints(const torch::Tensor& x) {
  const int64_t C = o_.in_channels(), H = o_.in_h(), W = o_.in_w(), K = o_.keypoints();
  TORCH_CHECK(x.dim() == 4 && x.size(1) == C && x.size(2) == H && x.size(3) == W, "SpatialSoftmax: expected [N,", C,
              ",", H, ",", W, "], got ", x.sizes());
  const int64_t N = x.size(0);
  auto f = nets(x).reshape({N * K, H * W});          // [N*K,H*W]
  auto att = torch::softmax(f / temperature, -1);    // [N*K,H*W]
  auto ex = (pos_x * att).sum(1, /*keepdim=*/true);  // [N*K,1]
  auto ey = (pos_y * att).sum(1, /*keepdim=*/true);  // [N*K,1]
  return torch::cat({ex, ey}, 1).view({N, K, 2});    // [N,K,2]
}

torch::Tensor SpatialSoftmaxImpl::forward(const torch::Tensor& x) {
  auto kp = Keypoints(x);               // [N,K,2]
  return kp.reshape({kp.size(0), -1});  // [N,2K] keypoint-major
}

// ---- one camera --------------------------------------------------------------------------

CameraEncoderImpl::CameraEncoderImpl(const ImageEncoderConfig& cfg, uint64_t seed, std::string name)
    : cfg_(cfg), name_(std::move(name)) {
  cfg.Validate("camera '" + name_ + "'");
  crop = register_module("crop", CropRandomizer(CropRandomizerOptions(cfg.image_size, cfg.crop_size).seed(seed)));
  const int64_t c = cfg.crop_size;

  if (cfg.trunk == "torchscript") {
    scripted_ = true;
    try {
      script_ = torch::jit::load(cfg.torchscript_path, torch::kCPU);
    } catch (const c10::Error& e) {
      TORCH_CHECK(false, "camera '", name_, "': cannot load TorchScript encoder '", cfg.torchscript_path,
                  "': ", e.what_without_backtrace());
    } catch (const std::exception& e) {
      TORCH_CHECK(false, "camera '", name_, "': cannot load TorchScript encoder '", cfg.torchscript_path,
                  "': ", e.what());
    }
    script_.eval();
    if (cfg.torchscript_dim > 0) {
      output_dim_ = cfg.torchscript_dim;
    } else {
      // probe the output width once with a blank crop
      auto y = RunScript(torch::zeros({1, 3, c, c}));  // [1,D]
      output_dim_ = y.size(1);
    }
    return;
  }

  int64_t channels = 0, side = 0;
  if (cfg.trunk == "resnet18") {
    resnet = register_module("trunk", ResNet18Trunk());
    channels = ResNet18TrunkImpl::kOutChannels;
    side = ResNet18TrunkImpl::OutputSize(c);
  } else {
    TORCH_CHECK(cfg.trunk == "light", "camera '", name_, "': unknown trunk '", cfg.trunk, "'");
    light = register_module("trunk", LightTrunk(cfg.light_channels));
    channels = cfg.light_channels;
    side = LightTrunkImpl::OutputSize(c);
  }
  TORCH_CHECK(side >= 1, "camera '", name_, "': crop ", c, " is too small for the ", cfg.trunk, " trunk");
  pool = register_module("pool", SpatialSoftmax(SpatialSoftmaxOptions(channels, side, side, cfg.keypoints)));
  fc = register_module("fc", torch::nn::Linear(2 * cfg.keypoints, cfg.feature_dim));
  output_dim_ = cfg.feature_dim;
}

torch::Tensor CameraEncoderImpl::RunScript(const torch::Tensor& pixels) {
  TORCH_CHECK(pixels.device() == script_device_, "camera '", name_, "': input on ", pixels.device(),
              " but the TorchScript encoder is on ", script_device_, " (move the encoder with ->to(device))");
  torch::NoGradGuard no_grad;  // frozen
  c10::IValue out = script_.forward({pixels});
  TORCH_CHECK(out.isTensor(), "camera '", name_, "': TorchScript encoder '", cfg_.torchscript_path, "' returned ",
              out.tagKind(), ", expected a tensor [N,D]");
  auto y = out.toTensor();
  const int64_t N = pixels.size(0);
  const bool ok = y.dim() == 2 && y.size(0) == N && (output_dim_ == 0 || y.size(1) == output_dim_);
  TORCH_CHECK(ok, "camera '", name_, "': TorchScript encoder '", cfg_.torchscript_path, "' mapped input ",
              pixels.sizes(), " to ", y.sizes(), ", expected [", N, ",",
              output_dim_ == 0 ? std::string("D") : std::to_string(output_dim_), "]");
  return y;
}

torch::Tensor CameraEncoderImpl::forward(const torch::Tensor& images) {
  const int64_t S = cfg_.image_size;
  TORCH_CHECK(images.dim() == 4 && images.size(1) == 3 && images.size(2) == S && images.size(3) == S, "camera '", name_,
              "': expected images [N,3,", S, ",", S, "], got ", images.sizes());
  auto cropped = crop(images);  // [N,3,c,c], still in the input dtype (uint8 crops are cheap)
  // uint8 or float, the values are 0..255 pixels
  const auto dtype = scripted_ ? torch::kFloat : fc->weight.scalar_type();
  auto pixels = cropped.to(dtype) / 255.0;  // [N,3,c,c] in [0,1]
  if (scripted_) return RunScript(pixels);  // [N,D]

  // on oneDNN, ResNet-18's training batches (8 x 31 frames) run ~8% faster in channels-last
  // (NHWC) layout, while deployment's single frames and 31-frame re-encodes run slower
  // (bench/bench_deploy.cc): NHWC from 64 images up. The layout changes no value beyond
  // float rounding.
  if (resnet && pixels.is_cpu() && pixels.size(0) >= 64 && !resnet->Packed(pixels))
    pixels = pixels.contiguous(torch::MemoryFormat::ChannelsLast);
  auto maps = resnet ? resnet(pixels) : light(pixels);  // [N,C',s,s]
  auto kp = pool(maps);                                 // [N,2K]
  return torch::relu(fc(kp));                           // [N,feature_dim]
}

void CameraEncoderImpl::to(torch::Device device, torch::Dtype dtype, bool non_blocking) {
  torch::nn::Module::to(device, dtype, non_blocking);
  // the frozen script keeps its own dtype (it gets float input)
  if (scripted_) {
    script_.to(device, non_blocking);
    script_device_ = device;
  }
}

void CameraEncoderImpl::to(torch::Dtype dtype, bool non_blocking) { torch::nn::Module::to(dtype, non_blocking); }

void CameraEncoderImpl::to(torch::Device device, bool non_blocking) {
  torch::nn::Module::to(device, non_blocking);
  if (scripted_) {
    script_.to(device, non_blocking);
    script_device_ = device;
  }
}

// ---- whole observation -------------------------------------------------------------------

ObsEncoderImpl::ObsEncoderImpl(const ObsEncoderConfig& cfg, uint64_t seed) : cfg_(cfg) {
  cfg.Validate("ObsEncoder");
  if (cfg.kind == "image") {
    cameras = register_module("cameras", torch::nn::ModuleDict());
    std::set<std::string> seen;
    for (size_t i = 0; i < cfg.image.cameras.size(); ++i) {
      const std::string& cam = cfg.image.cameras[i];
      TORCH_CHECK(!cam.empty() && cam.find('.') == std::string::npos, "ObsEncoder: camera name '", cam,
                  "' must be non-empty and contain no '.'");
      TORCH_CHECK(seen.insert(cam).second, "ObsEncoder: camera '", cam, "' listed twice in [", Join(cfg.image.cameras),
                  "]");
      CameraEncoder enc(cfg.image, MixSeed(seed, i), cam);
      cameras->update({{cam, enc.ptr()}});
      ordered_.push_back(enc);
      feature_dim_ += enc->output_dim();
    }
    return;
  }
  TORCH_CHECK(cfg.kind == "lowdim", "ObsEncoder: unknown kind '", cfg.kind, "'");
  if (cfg.lowdim_encoder == "identity") {
    feature_dim_ = cfg.lowdim_dim;
    return;
  }
  mlp = register_module("mlp", torch::nn::Sequential());
  int64_t in = cfg.lowdim_dim;
  for (int h : cfg.lowdim_hidden) {
    mlp_last_ = torch::nn::Linear(in, h);
    mlp->push_back(mlp_last_);
    mlp->push_back(torch::nn::ReLU());
    in = h;
  }
  feature_dim_ = in;
}

CameraEncoder ObsEncoderImpl::camera(const std::string& name) const {
  for (const auto& enc : ordered_)
    if (enc->name() == name) return enc;
  TORCH_CHECK(false, "ObsEncoder: no camera '", name, "' (cameras: ", Join(cfg_.image.cameras), ")");
}

torch::Tensor ObsEncoderImpl::forward(const std::map<std::string, torch::Tensor>& obs) {
  if (cfg_.kind == "lowdim") {
    auto it = obs.find("state");
    TORCH_CHECK(it != obs.end(), "ObsEncoder: lowdim observation needs key 'state' [N,", cfg_.lowdim_dim, "]");
    const auto& s = it->second;
    TORCH_CHECK(s.dim() == 2 && s.size(1) == cfg_.lowdim_dim, "ObsEncoder: 'state' expected [N,", cfg_.lowdim_dim,
                "], got ", s.sizes());
    if (!mlp) return s;                                          // [N,lowdim_dim]
    return mlp->forward(s.to(mlp_last_->weight.scalar_type()));  // [N,F]
  }
  std::vector<torch::Tensor> feats;
  int64_t N = -1;
  for (auto& enc : ordered_) {
    const std::string& cam = enc->name();
    auto it = obs.find(cam);
    if (it == obs.end()) {
      std::vector<std::string> keys;
      for (const auto& kv : obs) keys.push_back(kv.first);
      TORCH_CHECK(false, "ObsEncoder: observation has no camera '", cam, "' (expected [N,3,", cfg_.image.image_size,
                  ",", cfg_.image.image_size, "]; keys present: [", Join(keys), "])");
    }
    const auto& x = it->second;
    TORCH_CHECK(N < 0 || (x.dim() >= 1 && x.size(0) == N), "ObsEncoder: camera '", cam, "' has shape ", x.sizes(),
                " but the previous cameras have batch ", N);
    feats.push_back(enc->forward(x));  // [N,F_cam]
    N = x.size(0);
  }
  return torch::cat(feats, 1);  // [N,F]
}

std::vector<torch::Tensor> ObsEncoderImpl::fc_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& enc : ordered_)
    if (enc->fc)
      for (const auto& p : enc->fc->parameters()) out.push_back(p);
  if (mlp_last_)
    for (const auto& p : mlp_last_->parameters()) out.push_back(p);
  return out;
}

}  // namespace plex::models
