// libFuzzer target: the strict YAML config reader (plex/core/config.h) with `--set`
// overrides, on the structs that are read from YAML: training runs (plex/training/config.h:
// model, data and train sections, as `plex train --config F --set k=v` and the experiments
// read them), model configs alone (LoadModelConfig: `plex model-summary`, a checkpoint's
// config.yaml) and sampler configs (LoadSamplerConfig). The input is a YAML document, then
// after the first NUL byte one `key.path=value` override per line.
// It must load or throw plex::UserError; a crash, leak, hang, sanitizer report or any other
// exception type (a YAML::Exception escaping) is a bug. So is a loaded config that
//   - holds a number that is not finite (every Validate() assumes finite values), or
//   - does not read back from what ToYaml writes (the resolved config.yaml saved beside
//     every checkpoint and export must load again, to the same config).
// Corpus seeds: tests/fuzz/make-seeds.sh (the shipped experiments/configs/*.yaml, some with
// overrides).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/sampling/config.h"
#include "plex/core/config.h"
#include "plex/core/error.h"
#include "plex/models/config.h"
#include "plex/training/config.h"
#include "tests/fuzz/fuzz_file.h"

namespace {

// Visits every field of a config struct and traps on a number that is not finite.
class FiniteCheck {
 public:
  template <class T>
  void Visit(const char*, T* value) {
    Check(*value);
  }
  void Visit(const char* key, std::string* value, std::initializer_list<const char*>) { Visit(key, value); }
  template <class T, class Tag>  // a field with a validation tag (NonEmptyList, ...)
  void Visit(const char* key, T* value, Tag) {
    Visit(key, value);
  }

 private:
  template <class T>
  void Check(T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) __builtin_trap();
    } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
    } else if constexpr (plex::IsVector<T>::value) {
      for (auto& item : v) Check(item);
    } else {
      v.Serialize(this);
    }
  }
};

template <class T>
void CheckFinite(const T& config) {
  FiniteCheck check;
  const_cast<T&>(config).Serialize(&check);
}

// The checkpoint writer's layout of config.yaml: the model config under `model:`.
std::string CheckpointYaml(const plex::models::ModelConfig& m) {
  std::string out = "model:\n  ";
  for (char c : plex::ToYaml(m)) {
    out += c;
    if (c == '\n') out += "  ";
  }
  return out + "\n";
}

void Run(const std::string& yaml, const std::vector<std::string>& overrides) {
  // a training run from text (the experiments), then from a file (`plex train`)
  try {
    const plex::training::RunConfig c = plex::training::ParseRunConfig(yaml, "fuzz.yaml", overrides);
    CheckFinite(c);
    const std::string saved = plex::ToYaml(c);
    plex::training::RunConfig again;
    try {
      again = plex::training::ParseRunConfig(saved, "saved.yaml");
    } catch (const plex::UserError&) {
      __builtin_trap();  // what we write must read back
    }
    if (plex::ToYaml(again) != saved) __builtin_trap();
  } catch (const plex::UserError&) {}
  const std::string file =
      plex::fuzz::WriteInput("config.yaml", reinterpret_cast<const uint8_t*>(yaml.data()), yaml.size());
  try {
    (void)plex::training::LoadRunConfig(file, overrides);
  } catch (const plex::UserError&) {}
  // a model config alone, then through a checkpoint's config.yaml, then with `--set`
  // the way `plex import-reference` applies them
  try {
    const plex::models::ModelConfig m = plex::models::LoadModelConfig(file);
    CheckFinite(m);
    const std::string ckpt = plex::fuzz::WriteInput(
        "ckpt.yaml", reinterpret_cast<const uint8_t*>(CheckpointYaml(m).data()), CheckpointYaml(m).size());
    plex::models::ModelConfig again;
    try {
      again = plex::models::LoadModelConfig(ckpt);
    } catch (const plex::UserError&) {
      __builtin_trap();
    }
    if (plex::ToYaml(again) != plex::ToYaml(m)) __builtin_trap();
    try {
      YAML::Node root = YAML::Load(plex::ToYaml(m));
      for (const auto& o : overrides) plex::ApplyYamlOverride(root, o);
      plex::models::ModelConfig out;
      plex::LoadYamlString(YAML::Dump(root), "fuzz with --set", &out);
      out.Validate("fuzz with --set");
      CheckFinite(out);
    } catch (const plex::UserError&) {}
  } catch (const plex::UserError&) {}
  try {
    CheckFinite(plex::datasets::LoadSamplerConfig(file));
  } catch (const plex::UserError&) {}
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    size_t start = nul + 1;
    while (start <= input.size() && overrides.size() < 16) {
      size_t end = input.find('\n', start);
      if (end == std::string::npos) end = input.size();
      if (end > start) overrides.push_back(input.substr(start, end - start));  // blank lines are no --set
      start = end + 1;
    }
  }
  Run(input.substr(0, nul), overrides);
  return 0;
}
