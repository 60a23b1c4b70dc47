#include "plex/core/config.h"

#include <fstream>
#include <sstream>

namespace plex {

void YamlReader::Visit(const char* key, std::string* value,
                       std::initializer_list<const char*> valid) {
  Visit(key, value);
  for (const char* v : valid)
    if (*value == v) return;
  std::string list;
  for (const char* v : valid) list += (list.empty() ? "" : " | ") + std::string(v);
  ThrowAt(Join(key), "invalid value '" + *value + "' (valid: " + list + ")");
}

void YamlReader::CheckNoUnknownKeys() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (!seen_.count(key)) {
      std::string known;
      for (const auto& k : seen_) known += (known.empty() ? "" : ", ") + k;
      ThrowAt(Join(key), "unknown key (known keys here: " + known + ")");
    }
  }
}

void YamlReader::Fail(const std::string& key, const std::string& why) const {
  ThrowAt(Join(key), why);
}

void YamlReader::ThrowAt(const std::string& key, const std::string& why) const {
  throw UserError(file_ + ": key '" + key + "': " + why);
}

YAML::Node LoadYamlNode(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw UserError(file + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return YAML::Load(ss.str());
  } catch (const YAML::Exception& e) {
    throw UserError(file + ": YAML syntax error: " + e.what());
  }
}

}  // namespace plex
