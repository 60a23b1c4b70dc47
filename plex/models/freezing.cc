#include "plex/models/freezing.h"

#include <iomanip>
#include <sstream>

#include "plex/core/error.h"
#include "plex/models/image_encoder.h"

namespace plex::models {
namespace {
bool StartsWith(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }
bool AnyPrefix(const std::string& s, const std::vector<std::string>& ps) {
  for (const auto& p : ps)
    if (StartsWith(s, p)) return true;
  return false;
}
}  // namespace

void TuneRules::Group(const std::string& prefix, bool trainable) {
  covered_.push_back(prefix);
  if (trainable) trainable_.push_back(prefix);
}

void TuneRules::Encoder(const ObsEncoderImpl& enc, const std::string& prefix, const std::string& style) {
  covered_.push_back(prefix);
  if (style == "all") {
    trainable_.push_back(prefix);
  } else if (style == "fc") {
    for (const auto& t : enc.fc_parameters()) trainable_tensors_.insert(t.unsafeGetTensorImpl());
  } else if (style != "none") {
    throw UserError("tune.image_encoder: invalid style '" + style + "' (valid: all | fc | none)");
  }
}

void TuneRules::Transformer(const std::string& prefix, const std::string& gpt_prefix, int layers,
                            const std::vector<std::string>& extras, const std::vector<std::string>& heads,
                            const std::string& style) {
  covered_.push_back(prefix);
  for (const auto& e : extras) covered_.push_back(e);
  for (const auto& h : heads) covered_.push_back(h);
  if (style == "all") {
    trainable_.push_back(prefix);
    for (const auto& e : extras) trainable_.push_back(e);
    for (const auto& h : heads) trainable_.push_back(h);
    return;
  }
  if (style == "none") return;
  if (style != "last_block" && style != "linear_probe")
    throw UserError("tune: invalid transformer style '" + style + "' (valid: all | last_block | linear_probe | none)");
  if (style == "last_block") trainable_.push_back(gpt_prefix + "blocks." + std::to_string(layers - 1) + ".");
  trainable_.push_back(gpt_prefix + "ln_f.");
  for (const auto& h : heads) trainable_.push_back(h);
}

void TuneRules::Apply(torch::nn::Module& m) const {
  for (auto& p : m.named_parameters(true)) {
    const std::string& name = p.key();
    TORCH_INTERNAL_ASSERT(AnyPrefix(name, covered_), "no tune rule covers parameter ", name);
    const bool on = AnyPrefix(name, trainable_) || trainable_tensors_.count(p.value().unsafeGetTensorImpl());
    p.value().set_requires_grad(on);
  }
}

ParamReport ReportParameters(const torch::nn::Module& m, int depth) {
  ParamReport r;
  for (const auto& p : m.named_parameters(true)) {
    // component = the first `depth` dot-separated segments
    std::string comp;
    size_t pos = 0;
    for (int d = 0; d < depth; ++d) {
      size_t dot = p.key().find('.', pos);
      if (dot == std::string::npos) {
        comp = p.key();
        break;
      }
      comp = p.key().substr(0, dot);
      pos = dot + 1;
    }
    ComponentCount* row = nullptr;
    for (auto& existing : r.rows)
      if (existing.name == comp) row = &existing;
    if (!row) {
      r.rows.push_back({comp, 0, 0});
      row = &r.rows.back();
    }
    const int64_t n = p.value().numel();
    row->total += n;
    r.total += n;
    if (p.value().requires_grad()) {
      row->trainable += n;
      r.trainable += n;
    }
  }
  return r;
}

std::string FormatParamReport(const ParamReport& r) {
  std::ostringstream o;
  auto pct = [](int64_t a, int64_t b) { return b ? 100.0 * a / b : 0.0; };
  o << std::left << std::setw(40) << "component" << std::right << std::setw(14) << "parameters" << std::setw(14)
    << "trainable" << std::setw(9) << "%"
    << "\n";
  for (const auto& row : r.rows)
    o << std::left << std::setw(40) << row.name << std::right << std::setw(14) << row.total << std::setw(14)
      << row.trainable << std::setw(8) << std::fixed << std::setprecision(2) << pct(row.trainable, row.total) << "%\n";
  o << std::left << std::setw(40) << "total" << std::right << std::setw(14) << r.total << std::setw(14) << r.trainable
    << std::setw(8) << std::fixed << std::setprecision(2) << pct(r.trainable, r.total) << "%\n";
  return o.str();
}

std::vector<torch::Tensor> TrainableParameters(const torch::nn::Module& m) {
  std::vector<torch::Tensor> out;
  for (const auto& p : m.parameters(true))
    if (p.requires_grad()) out.push_back(p);
  return out;
}

}  // namespace plex::models
