#include "plex/models/summary.h"

#include <iomanip>
#include <sstream>

namespace plex::models {
namespace {
bool Matches(const std::string& name, const std::string& prefix) {
  return !prefix.empty() && name.compare(0, prefix.size(), prefix) == 0 &&
         (name.size() == prefix.size() || name[prefix.size()] == '.');
}
std::string Thousands(int64_t v) {
  std::string s = std::to_string(v < 0 ? -v : v), out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return (v < 0 ? "-" : "") + out;
}
}  // namespace

Summary Summarize(const PolicyImpl& policy) {
  Summary s;
  auto specs = policy.Components();
  std::vector<SummaryLine> lines(specs.size());
  SummaryLine other{"(other)", "", "not assigned to a component"};
  for (const auto& p : policy.named_parameters(true)) {
    const int64_t n = p.value().numel(), t = p.value().requires_grad() ? n : 0;
    SummaryLine* line = &other;
    for (size_t i = 0; i < specs.size(); ++i)
      if (Matches(p.key(), specs[i].prefix)) {
        line = &lines[i];
        break;
      }
    line->params += n;
    line->trainable += t;
    s.total += n;
    s.trainable += t;
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    auto& l = lines[i];
    l.component = specs[i].prefix.empty() ? "-" : specs[i].prefix;
    l.reference = specs[i].reference;
    l.note = specs[i].note;
    l.reference_params = l.params + specs[i].reference_extra;
    if (l.params == 0 && l.reference_params == 0) continue;  // absent in this configuration
    s.reference_total += l.reference_params;
    s.lines.push_back(l);
  }
  if (other.params) {
    s.reference_total += other.params;
    s.lines.push_back(other);
  }
  return s;
}

std::string FormatSummary(const Summary& s, const std::string& title) {
  std::ostringstream o;
  o << title << "\n";
  o << std::left << std::setw(36) << "component" << std::right << std::setw(13) << "parameters" << std::setw(13)
    << "trainable"
    << "   " << std::left << std::setw(42) << "reference (authors' code)" << std::right << std::setw(13) << "ref params"
    << "\n";
  o << std::string(36 + 13 + 13 + 3 + 42 + 13, '-') << "\n";
  for (const auto& l : s.lines) {
    o << std::left << std::setw(36) << l.component << std::right << std::setw(13) << Thousands(l.params)
      << std::setw(13) << Thousands(l.trainable) << "   " << std::left << std::setw(42) << l.reference << std::right
      << std::setw(13) << (l.reference.empty() ? "" : Thousands(l.reference_params)) << "\n";
  }
  o << std::string(36 + 13 + 13 + 3 + 42 + 13, '-') << "\n";
  o << std::left << std::setw(36) << "total" << std::right << std::setw(13) << Thousands(s.total) << std::setw(13)
    << Thousands(s.trainable) << "   " << std::left << std::setw(42) << "reference total" << std::right << std::setw(13)
    << Thousands(s.reference_total) << "\n";
  // subtotals of components split over several rows (e.g. an image encoder's trunk, pool, fc)
  std::vector<std::pair<std::string, std::pair<int64_t, int64_t>>> groups;
  for (const auto& l : s.lines) {
    const auto dot = l.component.find('.');
    if (dot == std::string::npos || l.component.rfind("obs_encoder", 0) != 0) continue;
    const std::string g = l.component.substr(0, dot);
    if (groups.empty() || groups.back().first != g) groups.push_back({g, {0, 0}});
    groups.back().second.first += l.params;
    groups.back().second.second += l.reference_params;
  }
  for (const auto& [g, counts] : groups)
    o << std::left << std::setw(36) << (g + " (all rows)") << std::right << std::setw(13) << Thousands(counts.first)
      << std::setw(13) << ""
      << "   " << std::left << std::setw(42) << "image_encoder (total)" << std::right << std::setw(13)
      << Thousands(counts.second) << "\n";
  char pct[32];
  std::snprintf(pct, sizeof pct, "%.2f%%", s.total ? 100.0 * s.trainable / s.total : 0.0);
  o << "trainable: " << pct << " of this model\n";
  bool header = false;
  for (const auto& l : s.lines) {
    if (l.reference_params == l.params || l.note.empty()) continue;
    if (!header) {
      o << "\nThe reference holds " << Thousands(s.reference_total - s.total)
        << " parameters that this model does not create:\n";
      header = true;
    }
    o << "  " << std::left << std::setw(42) << l.reference << std::right << std::setw(9)
      << Thousands(l.reference_params - l.params) << "  " << l.note << "\n";
  }
  return o.str();
}

}  // namespace plex::models
