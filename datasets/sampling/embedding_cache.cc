#include "datasets/sampling/embedding_cache.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "datasets/io/hdf5.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/hash.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;

// 128 bits from two FNV-1a lanes with different offsets: cache names must not collide
struct Hasher {
  Fnv1a64 a, b{0x84222325CBF29CE4ull};  // (cache names changed with this: old caches are rebuilt)
  void Add(const void* p, size_t n) {
    a.Add(p, n);
    b.Add(p, n);
  }
  void Add(const std::string& s) {
    a.AddField(s);
    b.AddField(s);
  }
  std::string Hex() const { return a.Hex() + b.Hex(); }
};

void HashTensor(Hasher* h, const std::string& name, const torch::Tensor& t) {
  h->Add(name);
  torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
  h->Add(std::string(c.dtype().name()));
  for (auto s : c.sizes()) h->Add(&s, sizeof(s));
  h->Add(c.data_ptr(), c.numel() * c.element_size());
}

}  // namespace

std::string EncoderFingerprint(const models::ObsEncoder& encoder) {
  Hasher h;
  h.Add(ToYaml(encoder->config()));
  for (const auto& p : encoder->named_parameters(true)) HashTensor(&h, p.key(), p.value());
  for (const auto& p : encoder->named_buffers(true)) HashTensor(&h, p.key(), p.value());
  return h.Hex();
}

std::shared_ptr<const EmbeddingTable> LoadOrBuildEmbeddings(const models::ObsEncoder& encoder_in,
                                                            const TrajectoryStore& store, const std::string& cache_dir,
                                                            int batch_frames, bool* built) {
  models::ObsEncoder encoder = encoder_in;
  const auto& cfg = encoder->config();
  if (cfg.kind != "image") throw plex::UserError("embedding cache: the encoder must be an image encoder");
  // the encoder's cameras, located in the store
  std::vector<size_t> cam_index;
  for (const auto& c : cfg.image.cameras) {
    auto it = std::find(store.cameras().begin(), store.cameras().end(), c);
    if (it == store.cameras().end())
      throw plex::UserError("embedding cache: dataset '" + store.config().path + "' has no camera '" + c + "'");
    cam_index.push_back(static_cast<size_t>(it - store.cameras().begin()));
  }
  if (store.height() != cfg.image.image_size || store.width() != cfg.image.image_size)
    throw plex::UserError("embedding cache: dataset '" + store.config().path + "' has " +
                          std::to_string(store.height()) + "x" + std::to_string(store.width()) +
                          " images, the encoder expects " + std::to_string(cfg.image.image_size));
  const std::string enc = EncoderFingerprint(encoder);
  Hasher kh;
  kh.Add(enc);
  kh.Add(store.Identity());
  auto table = std::make_shared<EmbeddingTable>();
  table->key = kh.Hex();
  table->dim = encoder->feature_dim();
  table->path = (fs::path(cache_dir) / ("emb-" + table->key + ".h5")).string();
  const int64_t F = table->dim;

  if (fs::exists(table->path)) {
    try {
      h5::Handle f = h5::OpenFile(table->path, false);
      const auto id = h5::ReadStringAttr(f.id(), "dataset", table->path).value_or("");
      const auto e = h5::ReadStringAttr(f.id(), "encoder", table->path).value_or("");
      if (id == store.Identity() && e == enc) {
        std::vector<double> v;
        table->traj.resize(store.size());
        for (size_t i = 0; i < store.size(); ++i) {
          h5::Handle ds = h5::OpenDataset(f.id(), "traj_" + std::to_string(i), table->path);
          h5::ReadRowsDouble(ds.id(), 0, store.traj(i).length, &v, table->path);
          if (static_cast<int64_t>(v.size()) != store.traj(i).length * F)
            throw plex::UserError(table->path + ": wrong size");
          table->traj[i].assign(v.begin(), v.end());
        }
        h5::Handle ds = h5::OpenDataset(f.id(), "blank", table->path);
        h5::ReadRowsDouble(ds.id(), 0, 1, &v, table->path);
        table->blank.assign(v.begin(), v.end());
        if (built) *built = false;
        return table;
      }
    } catch (const plex::UserError&) {
      // unreadable or stale: rebuild below
    }
  }

  // compute: eval mode (centre crop), no gradients, `batch_frames` frames per forward
  const bool was_training = encoder->is_training();
  encoder->eval();
  torch::NoGradGuard no_grad;
  const int64_t H = store.height(), W = store.width(), fb = H * W * 3;
  auto encode = [&](const std::vector<torch::Tensor>& per_cam) {  // each [n,3,H,W] uint8
    std::map<std::string, torch::Tensor> obs;
    for (size_t c = 0; c < per_cam.size(); ++c) obs[cfg.image.cameras[c]] = per_cam[c];
    return encoder->forward(obs).to(torch::kFloat32).contiguous();  // [n,F]
  };
  std::vector<uint8_t> hwc;
  table->traj.resize(store.size());
  for (size_t i = 0; i < store.size(); ++i) {
    const int64_t N = store.traj(i).length;
    table->traj[i].resize(static_cast<size_t>(N * F));
    for (int64_t s0 = 0; s0 < N; s0 += batch_frames) {
      const int64_t n = std::min<int64_t>(batch_frames, N - s0);
      std::vector<torch::Tensor> per_cam;
      for (size_t c : cam_index) {
        hwc.resize(static_cast<size_t>(n * fb));
        store.CopyFrames(i, c, s0, n, hwc.data());
        per_cam.push_back(torch::from_blob(hwc.data(), {n, H, W, 3}, torch::kUInt8).permute({0, 3, 1, 2}).contiguous());
      }
      torch::Tensor f = encode(per_cam);
      std::memcpy(table->traj[i].data() + s0 * F, f.data_ptr<float>(), static_cast<size_t>(n * F) * sizeof(float));
    }
  }
  {
    std::vector<torch::Tensor> zeros(cam_index.size(), torch::zeros({1, 3, H, W}, torch::kUInt8));
    torch::Tensor f = encode(zeros);
    table->blank.assign(f.data_ptr<float>(), f.data_ptr<float>() + F);
  }
  if (was_training) encoder->train();

  // through the atomic writer: a killed run never leaves a partial table under the cache name
  WriteAtomically(table->path, [&](const std::string& tmp) {
    h5::Handle f = h5::CreateFile(tmp);
    h5::WriteStringAttr(f.id(), "dataset", store.Identity());
    h5::WriteStringAttr(f.id(), "encoder", enc);
    h5::WriteIntAttr(f.id(), "dim", F);
    for (size_t i = 0; i < store.size(); ++i)
      h5::WriteDataset(f.id(), "traj_" + std::to_string(i), h5::Type::kFloat32, {store.traj(i).length, F},
                       table->traj[i].data(), 0, 1);
    h5::WriteDataset(f.id(), "blank", h5::Type::kFloat32, {1, F}, table->blank.data(), 0, 1);
  });
  if (built) *built = true;
  return table;
}

}  // namespace plex::datasets
