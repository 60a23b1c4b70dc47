#include "plex/models/image_encoder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include "tests/golden.h"

namespace plex::models {
namespace {

using plex::testing::AllClose;
using plex::testing::Golden;
using plex::testing::WithPrefix;

int64_t CountParams(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// Images whose pixel value is its own flat index h*S + w (exact in float32 up to 2^24), so a
// crop's top-left value tells its offsets.
torch::Tensor PositionCoded(int64_t n, int64_t s) {
  return torch::arange(s * s, torch::kFloat).view({1, 1, s, s}).expand({n, 1, s, s});  // [n,1,s,s]
}

ImageEncoderConfig LightConfig(std::vector<std::string> cameras) {
  ImageEncoderConfig c;
  c.cameras = std::move(cameras);
  c.trunk = "light";
  c.light_channels = 8;
  c.keypoints = 4;
  c.feature_dim = 6;
  return c;
}

std::string TempPath(const std::string& stem) {
  return (std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(::getpid()) + ".pt")).string();
}

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// ---- spatial softmax ---------------------------------------------------------------------

TEST(SpatialSoftmax, MatchesReference) {
  const auto& g = Golden("spatial_softmax");
  auto sd = WithPrefix(g, "state_dict");
  SpatialSoftmax pool(SpatialSoftmaxOptions(512, 3, 3, 32));
  // our own grid and temperature equal the reference buffers before anything is copied
  EXPECT_TRUE(AllClose(pool->pos_x, sd.at("pos_x"), 0.0));
  EXPECT_TRUE(AllClose(pool->pos_y, sd.at("pos_y"), 0.0));
  EXPECT_TRUE(AllClose(pool->temperature, sd.at("temperature"), 0.0));
  {
    torch::NoGradGuard ng;
    pool->nets->weight.copy_(sd.at("nets.weight"));
    pool->nets->bias.copy_(sd.at("nets.bias"));
  }
  pool->eval();
  torch::NoGradGuard ng;
  auto x = g.at("input/x");  // [2,512,3,3]
  EXPECT_TRUE(AllClose(pool->nets(x), g.at("inter/conv_out"), 1e-5));
  EXPECT_TRUE(AllClose(pool->Keypoints(x), g.at("output/keypoints"), 1e-5));
  EXPECT_TRUE(AllClose(pool->forward(x), g.at("output/flat"), 1e-5));
}

TEST(SpatialSoftmax, GridVariesAlongWidthForNonSquareMaps) {
  SpatialSoftmax pool(SpatialSoftmaxOptions(1, 2, 3, 1));
  EXPECT_TRUE(AllClose(pool->pos_x, torch::tensor({{-1.f, 0.f, 1.f, -1.f, 0.f, 1.f}}), 0.0));
  EXPECT_TRUE(AllClose(pool->pos_y, torch::tensor({{-1.f, -1.f, -1.f, 1.f, 1.f, 1.f}}), 0.0));
  // all attention on cell (h=1, w=2) -> keypoint (x=1, y=1)
  torch::NoGradGuard ng;
  pool->nets->weight.fill_(1.0);
  pool->nets->bias.zero_();
  auto x = torch::zeros({1, 1, 2, 3});
  x[0][0][1][2] = 100.0;
  EXPECT_TRUE(AllClose(pool->forward(x), torch::tensor({{1.f, 1.f}}), 1e-6));
  EXPECT_THROW(pool->forward(torch::zeros({1, 1, 3, 2})), c10::Error);
}

// ---- trunks ------------------------------------------------------------------------------

TEST(ResNet18Trunk, ParameterCountNamesAndShape) {
  ResNet18Trunk trunk;
  EXPECT_EQ(CountParams(*trunk), 11176512);
  auto params = trunk->named_parameters();
  auto buffers = trunk->named_buffers();
  for (const char* k : {"conv1.weight", "bn1.weight", "layer1.0.conv1.weight", "layer1.1.bn2.bias",
                        "layer2.0.downsample.0.weight", "layer2.0.downsample.1.weight", "layer4.1.conv2.weight"})
    EXPECT_TRUE(params.contains(k)) << k;
  EXPECT_TRUE(buffers.contains("layer3.0.downsample.1.running_mean"));
  EXPECT_FALSE(params.contains("layer1.0.downsample.0.weight"));
  EXPECT_FALSE(params.contains("conv1.bias"));
  EXPECT_EQ(params.size(), 60u);  // torchvision resnet18's 62 minus fc.weight, fc.bias

  EXPECT_EQ(ResNet18TrunkImpl::OutputSize(76), 3);
  trunk->eval();
  torch::NoGradGuard ng;
  auto y = trunk->forward(torch::rand({2, 3, 76, 76}));
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{2, 512, 3, 3}));
}

TEST(ResNet18Trunk, TorchvisionInit) {
  torch::manual_seed(0);
  ResNet18Trunk trunk;
  // kaiming_normal fan_out relu: std = sqrt(2 / (out * k * k)); layer4's 512x512x3x3 conv
  // has 2.4M samples, so its empirical std is within 1% of that
  auto w = trunk->layer4[1]->as<BasicBlock>()->conv2->weight;
  EXPECT_NEAR(w.std().item<double>(), std::sqrt(2.0 / (512 * 9)), 0.01 * std::sqrt(2.0 / (512 * 9)));
  EXPECT_TRUE(AllClose(trunk->bn1->weight, torch::ones({64}), 0.0));
  EXPECT_TRUE(AllClose(trunk->bn1->bias, torch::zeros({64}), 0.0));
}

TEST(LightTrunk, ShapeMatchesFormula) {
  LightTrunk trunk(8);
  EXPECT_EQ(LightTrunkImpl::OutputSize(76), 10);
  auto y = trunk->forward(torch::rand({2, 3, 76, 76}));
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{2, 8, 10, 10}));
  EXPECT_EQ(LightTrunkImpl::OutputSize(21), 3);
  EXPECT_EQ(trunk->forward(torch::rand({1, 3, 21, 21})).size(2), 3);
}

// ---- crop --------------------------------------------------------------------------------

TEST(CropRandomizer, EvalIsCentreCrop) {
  CropRandomizer crop(CropRandomizerOptions(84, 76).seed(3));
  crop->eval();
  auto x = torch::randint(0, 256, {3, 3, 84, 84}, torch::kUInt8);
  auto y = crop->forward(x);
  EXPECT_TRUE(torch::equal(y, x.narrow(2, 4, 76).narrow(3, 4, 76)));
  EXPECT_TRUE(torch::equal(crop->forward(x), y));  // no randomness in eval
}

TEST(CropRandomizer, CropAtMatchesNarrowPerImage) {
  auto x = torch::randn({3, 2, 10, 10});
  auto off = torch::tensor({0, 3, 5, 1, 2, 2}, torch::kLong).view({3, 2});  // (row, col)
  auto y = CropAt(x, off, 4);                                               // [3,2,4,4]
  for (int64_t n = 0; n < 3; ++n) {
    auto want = x[n].narrow(1, off[n][0].item<int64_t>(), 4).narrow(2, off[n][1].item<int64_t>(), 4);
    EXPECT_TRUE(torch::equal(y[n], want)) << "image " << n;
  }
}

TEST(CropRandomizer, TrainOffsetsInRangeAndCoverEnds) {
  CropRandomizer crop(CropRandomizerOptions(84, 76).seed(1));
  crop->train();
  const int64_t N = 512;
  auto y = crop->forward(PositionCoded(N, 84));                             // [N,1,76,76]
  auto corner = y.select(1, 0).select(1, 0).select(1, 0).to(torch::kLong);  // [N]
  auto row = corner.div(84, "floor"), col = corner.remainder(84);
  for (const auto& o : {row, col}) {
    EXPECT_EQ(o.min().item<int64_t>(), 0);
    EXPECT_EQ(o.max().item<int64_t>(), 7);
  }
  // each crop is a contiguous 76x76 window at its corner
  auto grid = (torch::arange(76).view({76, 1}) * 84 + torch::arange(76).view({1, 76})).to(torch::kFloat);
  EXPECT_TRUE(torch::equal(y.select(1, 0) - corner.to(torch::kFloat).view({N, 1, 1}), grid.expand({N, 76, 76})));
}

TEST(CropRandomizer, TrainCropsDifferAcrossImagesAndFollowSeed) {
  auto x = PositionCoded(16, 84);
  auto draw = [&](uint64_t seed) {
    CropRandomizer crop(CropRandomizerOptions(84, 76).seed(seed));
    return crop->forward(x);  // [16,1,76,76], modules start in training mode
  };
  auto a = draw(5);
  EXPECT_FALSE(torch::equal(a[0], a[1]) && torch::equal(a[1], a[2]) && torch::equal(a[2], a[3]));
  EXPECT_TRUE(torch::equal(a, draw(5)));
  EXPECT_FALSE(torch::equal(a, draw(6)));
  // the generator advances: two batches from one module differ
  CropRandomizer crop(CropRandomizerOptions(84, 76).seed(5));
  EXPECT_TRUE(torch::equal(crop->forward(x), a));
  EXPECT_FALSE(torch::equal(crop->forward(x), a));
}

// ---- camera and observation encoders -----------------------------------------------------

TEST(CameraEncoder, ResNet18ParameterCountAndShape) {
  ImageEncoderConfig cfg;  // paper defaults: resnet18, 32 keypoints, 64 features
  CameraEncoder enc(cfg, 0);
  EXPECT_EQ(CountParams(*enc), 11197088);
  EXPECT_EQ(enc->output_dim(), 64);
  ASSERT_TRUE(enc->fc);
  EXPECT_TRUE(enc->named_parameters().contains("trunk.layer4.1.bn2.weight"));
  EXPECT_TRUE(enc->named_buffers().contains("pool.pos_x"));
  enc->eval();
  torch::NoGradGuard ng;
  auto y = enc->forward(torch::randint(0, 256, {2, 3, 84, 84}, torch::kUInt8));
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{2, 64}));
  EXPECT_GE(y.min().item<float>(), 0.0f);  // ReLU output
}

TEST(CameraEncoder, Uint8AndFloatPixelsAgree) {
  torch::manual_seed(0);
  CameraEncoder enc(LightConfig({"corner"}), 0);
  enc->eval();
  auto img = torch::randint(0, 256, {2, 3, 84, 84}, torch::kUInt8);
  EXPECT_TRUE(AllClose(enc->forward(img), enc->forward(img.to(torch::kFloat)), 0.0));
}

TEST(ObsEncoder, CameraOrderMattersAndFeaturesConcatenateInConfigOrder) {
  torch::manual_seed(0);
  ObsEncoderConfig cfg;
  cfg.image = LightConfig({"left", "right"});
  ObsEncoder enc(cfg, 0);
  enc->eval();
  EXPECT_EQ(enc->feature_dim(), 12);
  auto a = torch::randint(0, 256, {2, 3, 84, 84}, torch::kUInt8);
  auto b = torch::randint(0, 256, {2, 3, 84, 84}, torch::kUInt8);
  torch::NoGradGuard ng;
  auto y = enc->forward({{"left", a}, {"right", b}});  // [2,12]
  EXPECT_TRUE(AllClose(y, torch::cat({enc->camera("left")->forward(a), enc->camera("right")->forward(b)}, 1), 0.0));
  auto swapped = enc->forward({{"left", b}, {"right", a}});
  EXPECT_FALSE(AllClose(y, swapped, 1e-6));
  // weights are per camera, registered under cameras.<cam>
  auto p = enc->named_parameters();
  EXPECT_TRUE(p.contains("cameras.left.fc.weight") && p.contains("cameras.right.trunk.conv1.weight"));
  EXPECT_FALSE(torch::equal(p["cameras.left.fc.weight"], p["cameras.right.fc.weight"]));
  EXPECT_EQ(enc->fc_parameters().size(), 4u);  // two cameras x (weight, bias)
}

TEST(ObsEncoder, MissingCameraOrBadShapeNamesIt) {
  ObsEncoderConfig cfg;
  cfg.image = LightConfig({"left", "right"});
  ObsEncoder enc(cfg, 0);
  auto img = torch::zeros({1, 3, 84, 84}, torch::kUInt8);
  auto missing = ThrownMessage([&] { enc->forward({{"left", img}}); });
  EXPECT_NE(missing.find("'right'"), std::string::npos) << missing;
  auto bad = ThrownMessage([&] { enc->forward({{"left", img}, {"right", torch::zeros({1, 3, 64, 64})}}); });
  EXPECT_NE(bad.find("'right'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("[N,3,84,84]"), std::string::npos) << bad;
  EXPECT_NE(bad.find("[1, 3, 64, 64]"), std::string::npos) << bad;
}

TEST(ObsEncoder, LightTrunkTrainsEndToEnd) {
  torch::manual_seed(0);
  ObsEncoderConfig cfg;
  cfg.image = LightConfig({"corner"});
  ObsEncoder enc(cfg, 7);
  enc->train();
  auto y = enc->forward({{"corner", torch::randint(0, 256, {4, 3, 84, 84}, torch::kUInt8)}});
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{4, 6}));
  y.sum().backward();
  auto trunk = enc->camera("corner")->light;
  for (auto* conv : {&trunk->conv1, &trunk->conv2, &trunk->conv3, &trunk->conv4}) {
    ASSERT_TRUE((*conv)->weight.grad().defined());
    EXPECT_GT((*conv)->weight.grad().abs().sum().item<double>(), 0.0);
  }
}

TEST(ObsEncoder, LowdimIdentityAndMlp) {
  ObsEncoderConfig cfg;
  cfg.kind = "lowdim";
  cfg.lowdim_dim = 5;
  ObsEncoder id(cfg, 0);
  EXPECT_EQ(id->feature_dim(), 5);
  EXPECT_TRUE(id->parameters().empty());
  EXPECT_TRUE(id->fc_parameters().empty());
  auto s = torch::randn({3, 5});
  EXPECT_TRUE(torch::equal(id->forward({{"state", s}}), s));
  EXPECT_THROW(id->forward({{"state", torch::randn({3, 4})}}), c10::Error);

  cfg.lowdim_encoder = "mlp";
  cfg.lowdim_hidden = {16, 7};
  ObsEncoder mlp(cfg, 0);
  EXPECT_EQ(mlp->feature_dim(), 7);
  auto y = mlp->forward({{"state", s}});
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{3, 7}));
  EXPECT_GE(y.min().item<float>(), 0.0f);
  auto fc = mlp->fc_parameters();
  ASSERT_EQ(fc.size(), 2u);
  EXPECT_EQ(fc[0].sizes(), (std::vector<int64_t>{7, 16}));
}

// ---- torchscript -------------------------------------------------------------------------

class TorchScriptEncoder : public ::testing::Test {
 protected:
  static constexpr int64_t kDim = 5;
  void SetUp() override {
    torch::manual_seed(0);
    torch::jit::Module m("MeanProject");
    w_ = torch::randn({kDim, 3});
    m.register_parameter("w", w_, /*is_buffer=*/false);
    m.define(R"(
def forward(self, x):
    m = x.mean(dim=[2, 3])
    return torch.matmul(m, self.w.t())
)");
    path_ = TempPath("plex_enc_script");
    m.save(path_);
  }
  void TearDown() override { std::filesystem::remove(path_); }

  ObsEncoderConfig Config(int dim) const {
    ObsEncoderConfig cfg;
    cfg.image.cameras = {"corner"};
    cfg.image.trunk = "torchscript";
    cfg.image.torchscript_path = path_;
    cfg.image.torchscript_dim = dim;
    return cfg;
  }

  torch::Tensor w_;  // [D,3]
  std::string path_;
};

TEST_F(TorchScriptEncoder, MatchesHandComputationOnCentreCropAndIsFrozen) {
  ObsEncoder enc(Config(0), 0);  // dim probed
  EXPECT_EQ(enc->feature_dim(), kDim);
  EXPECT_TRUE(enc->parameters().empty());
  EXPECT_TRUE(enc->fc_parameters().empty());
  EXPECT_TRUE(enc->camera("corner")->is_torchscript());
  enc->eval();
  auto img = torch::randint(0, 256, {2, 3, 84, 84}, torch::kUInt8);
  auto y = enc->forward({{"corner", img}});                                       // [2,D]
  auto centre = img.narrow(2, 4, 76).narrow(3, 4, 76).to(torch::kFloat) / 255.0;  // [2,3,76,76]
  auto want = torch::matmul(centre.mean({2, 3}), w_.t());                         // [2,D]
  EXPECT_TRUE(AllClose(y, want, 1e-6));
  EXPECT_FALSE(y.requires_grad());
  // training mode only changes the crop; the script still gets [N,3,76,76]
  enc->train();
  EXPECT_EQ(enc->forward({{"corner", img}}).sizes(), (std::vector<int64_t>{2, kDim}));
}

TEST_F(TorchScriptEncoder, WrongDeclaredDimNamesPathAndShapes) {
  ObsEncoder enc(Config(kDim + 1), 0);
  EXPECT_EQ(enc->feature_dim(), kDim + 1);
  auto msg = ThrownMessage([&] { enc->forward({{"corner", torch::zeros({2, 3, 84, 84})}}); });
  EXPECT_NE(msg.find(path_), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 5]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2,6]"), std::string::npos) << msg;
}

TEST_F(TorchScriptEncoder, BadPathIsNamed) {
  auto cfg = Config(0);
  cfg.image.torchscript_path = TempPath("plex_no_such_encoder");
  auto msg = ThrownMessage([&] { ObsEncoder enc(cfg, 0); });
  EXPECT_NE(msg.find(cfg.image.torchscript_path), std::string::npos) << msg;
}

}  // namespace
}  // namespace plex::models
