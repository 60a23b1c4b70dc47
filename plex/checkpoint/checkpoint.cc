#include "plex/checkpoint/checkpoint.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "plex/core/config.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/hash.h"
#include "plex/models/registry.h"

namespace plex::checkpoint {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string Require(const std::string& dir, const std::string& name) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw UserError(dir + ": no such checkpoint directory");
  const std::string p = (fs::path(dir) / name).string();
  if (!fs::exists(p)) throw UserError(dir + ": not a checkpoint directory (" + name + " is missing)");
  return p;
}

}  // namespace

void SavePolicyCheckpoint(const models::PolicyImpl& policy, const CheckpointMeta& meta, const std::string& dir,
                          const std::function<void(const std::string&)>& extra) {
  // a directory is replaced only if it is a checkpoint (or empty): never a user's other files
  std::error_code ec;
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec) && !fs::exists(fs::path(dir) / "meta.json"))
    throw UserError(dir + ": exists and is not a checkpoint directory (no meta.json); refusing to replace it");
  WriteAtomically(
      dir,
      [&](const std::string& tmp) {
        fs::create_directories(tmp);
        WriteFileAtomic((fs::path(tmp) / "config.yaml").string(), ModelConfigFileText(policy.config()));
        // flat archive under dotted names (named_parameters style), so a reader needs no module
        torch::serialize::OutputArchive ar;
        for (const auto& kv : policy.named_parameters()) ar.write(kv.key(), kv.value());
        for (const auto& kv : policy.named_buffers()) ar.write(kv.key(), kv.value(), /*is_buffer=*/true);
        ar.save_to((fs::path(tmp) / "model.pt").string());
        json j = {{"stage", meta.stage},
                  {"iteration", meta.iteration},
                  {"step", meta.step},
                  {"valid_loss", std::isfinite(meta.valid_loss) ? json(meta.valid_loss) : json(nullptr)},
                  {"run_dir", meta.run_dir},
                  {"library", LibraryVersion()}};
        if (extra) extra(tmp);
        // meta.json last: it lists the size and hash of every other file, verified on load
        json files = json::object();
        for (const auto& e : fs::directory_iterator(tmp)) {
          if (!e.is_regular_file()) continue;
          files[e.path().filename().string()] = {{"bytes", e.file_size()},
                                                 {"fnv1a64", HashFileFnv1a64(e.path().string())}};
        }
        j["files"] = files;
        WriteFileAtomic((fs::path(tmp) / "meta.json").string(), j.dump(2) + "\n");
      },
      OutputKind::kDirectory);
}

void VerifyCheckpointFile(const std::string& dir, const std::string& name) {
  const std::string p = Require(dir, name);
  const std::string meta = Require(dir, "meta.json");
  json j;
  try {
    j = json::parse(ReadFile(meta));
  } catch (const json::exception& e) {
    throw UserError(meta + ": not valid JSON (" + e.what() + "); the checkpoint is damaged");
  }
  if (!j.is_object() || !j.contains("files")) return;  // written before checksums were recorded
  const json& files = j["files"];
  if (!files.is_object() || !files.contains(name) || !files[name].is_object())
    throw UserError(meta + ": key 'files." + name + "' is missing; the checkpoint is damaged or was edited");
  const json& f = files[name];
  const auto bytes = fs::file_size(p);
  if (!f.contains("bytes") || !f["bytes"].is_number_unsigned() || f["bytes"].get<uint64_t>() != bytes)
    throw UserError(p + ": " + std::to_string(bytes) + " bytes, meta.json records " +
                    (f.contains("bytes") ? f["bytes"].dump() : std::string("no size")) +
                    "; the file is truncated or was replaced");
  const std::string hash = HashFileFnv1a64(p);
  if (!f.contains("fnv1a64") || !f["fnv1a64"].is_string() || f["fnv1a64"].get<std::string>() != hash)
    throw UserError(p + ": content hash " + hash + " does not match meta.json's " +
                    (f.contains("fnv1a64") ? f["fnv1a64"].dump() : std::string("(none)")) +
                    "; the file is corrupt or was edited");
}

models::ModelConfig LoadCheckpointConfig(const std::string& dir) {
  VerifyCheckpointFile(dir, "config.yaml");
  return models::LoadModelConfig(Require(dir, "config.yaml"));
}

CheckpointMeta LoadCheckpointMeta(const std::string& dir) {
  const std::string p = Require(dir, "meta.json");
  CheckpointMeta m;
  try {
    json j = json::parse(ReadFile(p));
    m.stage = j.value("stage", "");
    m.iteration = j.value("iteration", 0);
    m.step = j.value("step", int64_t{0});
    if (m.iteration < 0 || m.step < 0)
      throw UserError(p + ": iteration " + std::to_string(m.iteration) + " and step " + std::to_string(m.step) +
                      " must be >= 0");
    m.valid_loss = j["valid_loss"].is_number() ? j["valid_loss"].get<double>() : NAN;
    m.run_dir = j.value("run_dir", "");
  } catch (const json::exception& e) {
    throw UserError(p + ": " + e.what());
  }
  return m;
}

void LoadWeightsInto(models::PolicyImpl& policy, const std::string& dir) {
  const std::string p = Require(dir, "model.pt");
  VerifyCheckpointFile(dir, "model.pt");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(p);
  } catch (const c10::Error& e) {
    throw UserError(p + ": not a model archive: " + e.what_without_backtrace());
  }
  torch::NoGradGuard no_grad;
  auto load = [&](const std::string& name, torch::Tensor& t, bool is_buffer) {
    torch::Tensor v;
    if (!ar.try_read(name, v, is_buffer))
      throw UserError(p + ": parameter '" + name +
                      "' is missing (was the checkpoint written by another model config?)");
    if (v.sizes() != t.sizes())
      throw UserError(p + ": parameter '" + name + "' has shape " + c10::str(v.sizes()) + ", the model expects " +
                      c10::str(t.sizes()));
    t.copy_(v);
  };
  for (auto& kv : policy.named_parameters()) load(kv.key(), kv.value(), false);
  for (auto& kv : policy.named_buffers()) load(kv.key(), kv.value(), true);
}

models::Policy LoadPolicy(const std::string& dir, const torch::Device& device) {
  models::Policy policy = models::MakePolicy(LoadCheckpointConfig(dir));
  LoadWeightsInto(*policy, dir);
  policy->to(device);
  policy->eval();
  return policy;
}

std::string ModelConfigFileText(const models::ModelConfig& config) {
  // every line of the config's YAML indented under `model:`
  std::string out = "model:\n  ";
  for (char c : ToYaml(config)) {
    out += c;
    if (c == '\n') out += "  ";
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  if (out.back() != '\n') out += '\n';
  return out;
}

}  // namespace plex::checkpoint
