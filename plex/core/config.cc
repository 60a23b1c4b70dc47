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

void ApplyYamlOverride(YAML::Node root, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw UserError("--set " + spec + ": expected key.path=value");
  const std::string path = spec.substr(0, eq), text = spec.substr(eq + 1);
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw UserError("--set " + spec + ": cannot parse the value: " + e.msg);
  }
  std::vector<std::string> keys;
  for (size_t start = 0;;) {
    const auto dot = path.find('.', start);
    keys.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // walk with fresh handles: yaml-cpp nodes alias, so reassigning one would rewrite the tree
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < keys.size(); ++i) {
    if (keys[i].empty()) throw UserError("--set " + spec + ": empty key in '" + path + "'");
    YAML::Node next = chain.back()[keys[i]];
    if (next && !next.IsMap()) throw UserError("--set " + spec + ": '" + keys[i] + "' is not a map");
    if (!next) chain.back()[keys[i]] = YAML::Node(YAML::NodeType::Map);
    chain.push_back(chain.back()[keys[i]]);
  }
  chain.back()[keys.back()] = value;
}

}  // namespace plex
