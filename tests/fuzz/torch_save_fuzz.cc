// libFuzzer target: the torch.save reader (plex/models/torch_save.h), which `plex reference`
// and ImportReferenceCheckpoint use on the authors' checkpoints: zip archives (LibTorch's
// PyTorchStreamReader, then our pickle interpreter) and the legacy stream. Each input is one
// file. It must load or throw plex::UserError; a crash, leak, hang, sanitizer report or any
// other exception (c10::Error included) is a bug. Every tensor it returns must lie inside its
// storage: this file reads the first and the last element of each through its strides, so
// ASan (LibTorch itself is not instrumented) sees any out-of-bounds view.
// Corpus seeds: tests/data/torch_save/*.pt (made by make_fixtures.py there with Python torch).
// Not covered: the native checkpoints' model.pt (torch::serialize::InputArchive is LibTorch's
// TorchScript reader, none of our code) and their config.yaml (see config_fuzz.cc).
#include <cstddef>
#include <cstdint>

#include "plex/core/error.h"
#include "plex/models/torch_save.h"
#include "tests/fuzz/fuzz_file.h"

namespace {

// Reads one element at index `idx` of `t` the way any kernel would address it.
void Touch(const torch::Tensor& t, const std::vector<int64_t>& idx) {
  const auto* base = static_cast<const volatile uint8_t*>(t.data_ptr());
  int64_t off = 0;
  for (size_t d = 0; d < idx.size(); ++d) off += idx[d] * t.stride(d);
  const int64_t item = static_cast<int64_t>(t.element_size());
  uint8_t sink = 0;
  for (int64_t b = 0; b < item; ++b) sink ^= base[off * item + b];
  (void)sink;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = plex::fuzz::WriteInput("input.pt", data, size);
  try {
    const plex::models::TensorDictFile f = plex::models::ReadTensorDictFile(path);
    if (f.format != "zip" && f.format != "legacy") __builtin_trap();
    if (f.order.size() != f.tensors.size()) __builtin_trap();
    for (const auto& key : f.order) {
      auto it = f.tensors.find(key);
      if (it == f.tensors.end()) __builtin_trap();
      const torch::Tensor& t = it->second;
      if (!t.defined() || t.device() != torch::kCPU) __builtin_trap();
      if (t.numel() == 0) continue;
      std::vector<int64_t> first(t.dim(), 0), last(t.dim());
      for (int64_t d = 0; d < t.dim(); ++d) last[d] = t.size(d) - 1;
      Touch(t, first);
      Touch(t, last);
    }
  } catch (const plex::UserError&) {}
  return 0;
}
