#include "tests/golden.h"

#include <fstream>
#include <iterator>
#include <sstream>

namespace plex::testing {

const TensorMap& Golden(const std::string& name) {
  static std::map<std::string, TensorMap> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const std::string path = std::string(PLEX_GOLDEN_DIR) + "/" + name + ".pt";
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("golden file missing: " + path);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  c10::IValue iv = torch::pickle_load(bytes);
  TensorMap out;
  for (const auto& kv : iv.toGenericDict()) out[kv.key().toStringRef()] = kv.value().toTensor();
  return cache.emplace(name, std::move(out)).first->second;
}

TensorMap WithPrefix(const TensorMap& all, const std::string& prefix) {
  TensorMap out;
  const std::string p = prefix + "/";
  for (const auto& [k, v] : all)
    if (k.compare(0, p.size(), p) == 0) out[k.substr(p.size())] = v;
  return out;
}

::testing::AssertionResult AllClose(const torch::Tensor& a, const torch::Tensor& b, double atol, double rtol) {
  if (a.sizes() != b.sizes()) {
    std::ostringstream m;
    m << "shape " << a.sizes() << " vs " << b.sizes();
    return ::testing::AssertionFailure() << m.str();
  }
  auto da = a.detach().to(torch::kDouble), db = b.detach().to(torch::kDouble);
  auto excess = (da - db).abs() - (atol + rtol * db.abs());
  auto worst = excess.max().item<double>();
  if (worst <= 0) return ::testing::AssertionSuccess();
  auto idx = excess.flatten().argmax().item<int64_t>();
  std::ostringstream m;
  m << "max excess " << worst << " at flat index " << idx << ": " << da.flatten()[idx].item<double>() << " vs "
    << db.flatten()[idx].item<double>() << " (max abs diff " << (da - db).abs().max().item<double>() << ")";
  return ::testing::AssertionFailure() << m.str();
}

}  // namespace plex::testing
