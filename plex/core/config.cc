#include "plex/core/config.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace plex {

// ---- rules -------------------------------------------------------------------------------

Rule Rule::operator&(const Rule& o) const {
  Rule r = *this;
  // the tighter end of each side
  if (o.lo > r.lo || (o.lo == r.lo && o.lo_open)) {
    r.lo = o.lo;
    r.lo_open = o.lo_open;
  }
  if (o.hi < r.hi || (o.hi == r.hi && o.hi_open)) {
    r.hi = o.hi;
    r.hi_open = o.hi_open;
  }
  r.required = r.required || o.required;
  if (!o.hint.empty()) r.hint += (r.hint.empty() ? "" : "; ") + o.hint;
  if (!o.one_of.empty()) {
    if (r.one_of.empty()) {
      r.one_of = o.one_of;
    } else {  // both lists: what both allow
      std::vector<std::string> both;
      for (const auto& v : r.one_of)
        if (std::find(o.one_of.begin(), o.one_of.end(), v) != o.one_of.end()) both.push_back(v);
      r.one_of = both;
    }
  }
  r.active = r.active && o.active;
  if (!o.when.empty()) r.when += (r.when.empty() ? "" : " and ") + o.when;
  return r;
}

bool Rule::Contains(double v) const {
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open ? v < hi : v <= hi;
  return above_lo && below_hi;  // NaN: neither
}

std::string ConfigNumber(double v) {
  char buf[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string Rule::RangeText() const {
  if (lo > -kInf && hi < kInf)
    return std::string("in ") + (lo_open ? "(" : "[") + ConfigNumber(lo) + ", " + ConfigNumber(hi) +
           (hi_open ? ")" : "]");
  if (lo > -kInf) return (lo_open ? "> " : ">= ") + ConfigNumber(lo);
  if (hi < kInf) return (hi_open ? "< " : "<= ") + ConfigNumber(hi);
  return "any number";
}

Rule AtLeast(double lo) {
  Rule r;
  r.lo = lo;
  return r;
}

Rule Above(double lo) {
  Rule r;
  r.lo = lo;
  r.lo_open = true;
  return r;
}

Rule AtMost(double hi) {
  Rule r;
  r.hi = hi;
  return r;
}

Rule Below(double hi) {
  Rule r;
  r.hi = hi;
  r.hi_open = true;
  return r;
}

Rule Required(std::string hint) {
  Rule r;
  r.required = true;
  r.hint = std::move(hint);
  return r;
}

Rule OneOf(std::initializer_list<const char*> valid) {
  Rule r;
  for (const char* v : valid) r.one_of.emplace_back(v);
  return r;
}

Rule CheckedIf(bool condition, std::string when) {
  Rule r;
  r.active = condition;
  r.when = std::move(when);
  return r;
}

std::string InvalidValueText(const std::string& value, const std::vector<std::string>& valid) {
  std::string list;
  for (const auto& v : valid) list += (list.empty() ? "" : " | ") + v;
  return "invalid value '" + value + "' (valid: " + list + ")";
}

// ---- ConfigChecker -------------------------------------------------------------------------

void ConfigChecker::Visit(const char* key, std::string* value, std::initializer_list<const char*> valid) {
  Walk(Join(key), *value, OneOf(valid));
}

void ConfigChecker::Fail(const std::string& key, const std::string& why) const { Throw(Join(key), why); }

void ConfigChecker::Throw(const std::string& path, const std::string& why) const {
  throw UserError(where_ + ": key '" + path + "': " + why);  // YamlReader::ThrowAt's format
}

bool ConfigChecker::IsOneOf(const std::string& v, const std::vector<std::string>& valid) {
  return std::find(valid.begin(), valid.end(), v) != valid.end();
}

// ---- YamlReader ----------------------------------------------------------------------------

void YamlReader::Visit(const char* key, std::string* value, std::initializer_list<const char*> valid) {
  Visit(key, value);
  for (const char* v : valid)
    if (*value == v) return;
  ThrowAt(Join(key), InvalidValueText(*value, std::vector<std::string>(valid.begin(), valid.end())));
}

void YamlReader::CheckNoUnknownKeys() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    // a list or map as a key (`? [a]: 1`) is no field name; as<std::string>() would throw
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : YAML::Dump(kv.first);
    if (!seen_.count(key)) {
      std::string known;
      for (const auto& k : seen_) known += (known.empty() ? "" : ", ") + k;
      ThrowAt(Join(key), "unknown key (known keys here: " + known + ")");
    }
  }
}

void YamlReader::Fail(const std::string& key, const std::string& why) const { ThrowAt(Join(key), why); }

void YamlReader::ThrowAt(const std::string& key, const std::string& why) const {
  throw UserError(file_ + ": key '" + key + "': " + why);
}

namespace {

// yaml-cpp keeps both entries of a repeated key and lookups find the first, while PyYAML (and
// most readers) keep the last: the same file would mean two things, so a repeat is an error.
// Aliases make the tree a graph: each map or list is checked once (aliases of aliases would
// take exponential time), and one inside its own anchor (`a: &x [*x]`) is refused: a cycle
// would recurse forever here and in every reader after.
void CheckNoDuplicateKeys(const YAML::Node& node, const std::string& origin, const std::string& path,
                          std::vector<YAML::Node>* open, std::vector<YAML::Node>* done) {
  if (!node.IsMap() && !node.IsSequence()) return;
  for (const auto& n : *open)
    if (n.is(node)) throw UserError(origin + ": key '" + path + "': an alias inside its own anchor (a cycle)");
  for (const auto& n : *done)
    if (n.is(node)) return;
  open->push_back(node);
  if (node.IsMap()) {
    std::map<std::string, int> lines;
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : YAML::Dump(kv.first);
      const std::string full = path.empty() ? key : path + "." + key;
      const int line = kv.first.Mark().line + 1;
      const auto [it, fresh] = lines.emplace(key, line);
      if (!fresh)
        throw UserError(origin + ": key '" + full + "': given twice (lines " + std::to_string(it->second) + " and " +
                        std::to_string(line) + "); keep one");
      CheckNoDuplicateKeys(kv.second, origin, full, open, done);
    }
  } else {
    for (size_t i = 0; i < node.size(); ++i)
      CheckNoDuplicateKeys(node[i], origin, path + "[" + std::to_string(i) + "]", open, done);
  }
  open->pop_back();
  done->push_back(node);
}

}  // namespace

YAML::Node ParseYaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw UserError(origin + ": YAML syntax error: " + e.what());
  }
  std::vector<YAML::Node> open, done;
  CheckNoDuplicateKeys(root, origin, "", &open, &done);
  return root;
}

YAML::Node LoadYamlNode(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw UserError(file + ": is a directory, expected a YAML config file");
  std::ifstream in(file);
  if (!in) throw UserError(file + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseYaml(ss.str(), file);
}

void ApplyYamlOverride(YAML::Node root, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) throw UserError("--set " + spec + ": expected key.path=value");
  const std::string path = spec.substr(0, eq), text = spec.substr(eq + 1);
  const YAML::Node value = ParseYaml(text, "--set " + spec + ": the value");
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
