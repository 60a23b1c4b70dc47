// Checkpoints of the authors' Python implementation, in and out (`plex import-reference`,
// `plex export-reference`; docs/reference-interop.md).
//
// Import reads what the authors' trainer writes, `torch.save(model.state_dict())` (an
// OrderedDict; the zip and the legacy serialization), checks every alias equal to what it
// aliases, maps every reference key to ours (plex/models/reference_interop.h) and writes a
// normal plex checkpoint directory that `plex eval`, `plex export` and `train.init` accept.
// The reference-only tensors (parameters the reference creates and never uses, such as
// GPT-2's `wte` and `predict_proprio`, and recomputed buffers such as the causal masks) are
// kept verbatim beside it in `reference_extra.pt`, so export gives every tensor back.
//
// Export writes our weights under the reference's names, plus the aliases, plus the kept
// reference-only tensors: a dict that the authors' `model.load_state_dict(sd)` accepts.
// Without kept tensors (a checkpoint trained here) that needs `strict=False`, unless
// `strict` asks for the reference-only tensors to be made (see ExportReferenceStateDict).
#pragma once

#include <string>

namespace plex::models {
struct ModelConfig;
struct TensorDictFile;
}  // namespace plex::models

namespace plex::exporting {

// File inside a checkpoint directory that holds the reference-only tensors of an import.
inline constexpr const char* kReferenceExtraFile = "reference_extra.pt";

struct ReferenceImportReport {
  std::string format;      // "zip" | "legacy"
  size_t file_keys = 0;    // entries in the file
  size_t aliases = 0;      // of them, aliases checked equal and dropped
  size_t mapped = 0;       // copied into our parameters and buffers
  size_t kept = 0;         // reference-only tensors kept in reference_extra.pt
  int64_t parameters = 0;  // elements copied into our model
};

// Imports `state_dict_path` into a fresh model built from `config` and writes the checkpoint
// directory `out_dir` (atomically). UserError naming the file and key for anything that does
// not fit: a missing or extra key, a shape, an alias that differs from its original.
ReferenceImportReport ImportReferenceCheckpoint(const std::string& state_dict_path, const models::ModelConfig& config,
                                                const std::string& out_dir);
// The same for a file already read (models::ReadTensorDictFile); `origin` names it in messages.
ReferenceImportReport ImportReferenceCheckpoint(const models::TensorDictFile& file, const std::string& origin,
                                                const models::ModelConfig& config, const std::string& out_dir);

struct ReferenceExportReport {
  size_t keys = 0;         // entries written
  size_t aliases = 0;      // of them aliases
  size_t kept = 0;         // reference-only tensors from reference_extra.pt
  size_t synthesized = 0;  // reference-only tensors made for `strict`
};

// Writes the checkpoint at `checkpoint_dir` as a reference state_dict file (atomically).
// With `strict`, the reference-only tensors missing from the checkpoint are made as the
// reference's constructor makes them (unused parameters zero; masks and frequencies
// computed), so `load_state_dict(sd, strict=True)` accepts the file; kinds without a
// reference twin, or options whose reference layout is not known, are a UserError.
ReferenceExportReport ExportReferenceStateDict(const std::string& checkpoint_dir, const std::string& out, bool strict);

}  // namespace plex::exporting
