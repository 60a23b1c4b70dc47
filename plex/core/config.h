// Strict YAML configs in the Drake style: a config is a plain struct with in-class defaults
// and one `template <class A> void Serialize(A* a)` that lists its fields once, each with the
// rule its values obey. The same list drives reading (unknown keys, wrong types and values
// outside a string's list are errors that name the file and the full key path), writing (the
// resolved config saved beside every checkpoint and export) and checking (ConfigChecker: every
// rule, then the struct's own cross-field checks, with the full key path and the value found).
//
//   struct FooConfig {
//     int layers = 3;
//     int heads = 1;
//     double dropout = 0.1;
//     std::string kind = "a";
//     template <class A> void Serialize(A* a) {
//       a->Visit("layers", &layers, AtLeast(1));
//       a->Visit("heads", &heads, AtLeast(1));
//       a->Visit("dropout", &dropout, AtLeast(0) & Below(1));   // [0, 1)
//       a->Visit("kind", &kind, {"a", "b"});                    // checked as it is read, too
//     }
//     void Check(ConfigChecker* c) const {                     // optional: what spans fields
//       c->Expect(layers % heads == 0, "heads", "must divide layers=" + std::to_string(layers));
//     }
//   };
//   CheckConfig(foo, "run.yaml", "model.foo");  // run.yaml: key 'model.foo.layers': must be >= 1, got 0
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "plex/core/error.h"

namespace plex {

// Tag for a list field whose default is spelled by leaving the key out: an empty list given
// in the file is an error (else `[]` would silently mean the default).
struct NonEmptyList {};

// What a field's values must obey, declared beside it in Serialize (one argument; join parts
// with &). ConfigChecker checks it; YamlReader and YamlWriter ignore it.
//   numbers   AtLeast(lo) >=, Above(lo) >, AtMost(hi) <=, Below(hi) <; both ends:
//             AtLeast(0) & Below(1) is [0, 1). Every float must be finite, ruled or not.
//   strings   Required(): not empty; OneOf({...}): one of these (a string field's own list is
//             spelled `{"a", "b"}`, and the reader checks that one as it reads)
//   lists     Required(): at least one entry; a number rule or OneOf applies to every entry
//   any field CheckedIf(cond, "kind = x"): its rules (a nested config: all of them) apply only
//             when cond holds; the text is said in the message ("... when kind = x")
struct Rule {
  Rule() {}  // not an aggregate: a braced list of strings never converts to a Rule
  Rule operator&(const Rule& other) const;

  bool HasRange() const { return lo > -kInf || hi < kInf; }
  bool Contains(double v) const;  // false for NaN
  std::string RangeText() const;  // ">= 1", "> 0", "in [0, 1)"

  // what the functions below set
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool required = false;
  std::string hint;                 // Required's "(...)" after the message
  std::vector<std::string> one_of;  // empty: any value
  bool active = true;               // CheckedIf's condition
  std::string when;                 // CheckedIf's text
};

Rule AtLeast(double lo);
Rule Above(double lo);
Rule AtMost(double hi);
Rule Below(double hi);
Rule Required(std::string hint = "");
Rule OneOf(std::initializer_list<const char*> valid);
Rule CheckedIf(bool condition, std::string when = "");

// A number as the checker's messages write it: the shortest text that reads back as `v`.
std::string ConfigNumber(double v);

// "invalid value 'x' (valid: a | b)": the one wording of a value outside its list.
std::string InvalidValueText(const std::string& value, const std::vector<std::string>& valid);

template <class T>
struct IsVector : std::false_type {};
template <class U>
struct IsVector<std::vector<U>> : std::true_type {};

// Reads a struct from a YAML map. Keys absent from the map keep their defaults; keys the
// struct does not list are an error.
class YamlReader {
 public:
  YamlReader(YAML::Node node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

  template <class T>
  void Visit(const char* key, T* value) {
    seen_.insert(key);
    if (!node_ || !node_.IsMap()) return;
    YAML::Node child = node_[key];
    if (!child) return;
    Read(child, Join(key), value);
  }

  // A string field restricted to a list of valid values.
  void Visit(const char* key, std::string* value, std::initializer_list<const char*> valid);

  template <class T>
  void Visit(const char* key, std::vector<T>* value, NonEmptyList) {
    Visit(key, value);
    if (node_ && node_.IsMap() && node_[key] && value->empty())
      ThrowAt(Join(key), "an empty list; leave the key out for the default, or give at least one entry");
  }

  // The rule is ConfigChecker's: reading only reads.
  template <class T>
  void Visit(const char* key, T* value, const Rule&) {
    Visit(key, value);
  }

  // Throws UserError on keys the struct did not Visit.
  void CheckNoUnknownKeys() const;

  [[noreturn]] void Fail(const std::string& key, const std::string& why) const;

 private:
  std::string Join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  template <class T>
  void Read(const YAML::Node& n, const std::string& key, T* value) {
    if constexpr (std::is_same_v<T, bool> || std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      if (!n.IsScalar()) ThrowAt(key, "expected a scalar");
      try {
        *value = n.as<T>();
      } catch (const YAML::Exception&) {
        ThrowAt(key, "cannot read '" + n.Scalar() + "' as " + TypeName<T>());
      }
      // .nan passes every `x < lo || x > hi` check of the Validate()s; .inf means nothing here
      if constexpr (std::is_floating_point_v<T>)
        if (!std::isfinite(*value)) ThrowAt(key, "'" + n.Scalar() + "' is not a finite number");
    } else if constexpr (IsVector<T>::value) {
      if (!n.IsSequence()) ThrowAt(key, "expected a list");
      value->clear();
      for (std::size_t i = 0; i < n.size(); ++i) {
        typename T::value_type item{};
        Read(n[i], key + "[" + std::to_string(i) + "]", &item);
        value->push_back(std::move(item));
      }
    } else {
      // a nested config struct
      if (!n.IsMap()) ThrowAt(key, "expected a map");
      YamlReader sub(n, file_, key);
      value->Serialize(&sub);
      sub.CheckNoUnknownKeys();
    }
  }

  template <class T>
  static const char* TypeName() {
    if constexpr (std::is_same_v<T, bool>) return "a bool";
    if constexpr (std::is_integral_v<T>) return "an integer";
    if constexpr (std::is_floating_point_v<T>) return "a number";
    return "a string";
  }

  [[noreturn]] void ThrowAt(const std::string& key, const std::string& why) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> seen_;
};

// Writes a struct as a YAML map (used for resolved configs).
class YamlWriter {
 public:
  explicit YamlWriter(YAML::Emitter* out) : out_(out) {}

  template <class T>
  void Visit(const char* key, T* value) {
    *out_ << YAML::Key << key << YAML::Value;
    Write(*value);
  }
  void Visit(const char* key, std::string* value, std::initializer_list<const char*>) { Visit(key, value); }
  template <class T>
  void Visit(const char* key, std::vector<T>* value, NonEmptyList) {
    if (!value->empty()) Visit(key, value);  // the default is the key left out: `[]` would not read back
  }
  template <class T>
  void Visit(const char* key, T* value, const Rule&) {
    Visit(key, value);
  }

 private:
  template <class T>
  void Write(T& v) {
    if constexpr (std::is_same_v<T, bool> || std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      *out_ << v;
    } else if constexpr (IsVector<T>::value) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (auto& item : v) Write(item);
      *out_ << YAML::EndSeq;
    } else {
      *out_ << YAML::BeginMap;
      v.Serialize(this);
      *out_ << YAML::EndMap;
    }
  }
  YAML::Emitter* out_;
};

// Checks a config struct against the rules its Serialize declares, depth first, then each
// struct's own `void Check(ConfigChecker* c) const` when it has one (after its fields, so a
// cross-field check may assume every field obeys its rule). The first violation throws
// UserError in the reader's format, `WHERE: key 'FULL.KEY.PATH': WHY`, the path being the
// struct's place in the file (root) joined with the keys below it.
class ConfigChecker {
 public:
  ConfigChecker(std::string where, std::string path) : where_(std::move(where)), path_(std::move(path)) {}

  template <class T>
  void Visit(const char* key, T* value) {
    Walk(Join(key), *value, Rule());
  }
  template <class T>
  void Visit(const char* key, T* value, const Rule& rule) {
    if (rule.active) Walk(Join(key), *value, rule);
  }
  void Visit(const char* key, std::string* value, std::initializer_list<const char*> valid);
  template <class T>
  void Visit(const char* key, T* value, NonEmptyList) {  // the reader's rule: here any list
    Visit(key, value);
  }

  // Cross-field checks, `key` relative to the struct being checked ("heads", "planner.heads"):
  // throws `WHERE: key 'PATH.key': why` unless ok.
  void Expect(bool ok, const std::string& key, const std::string& why) const {
    if (!ok) Fail(key, why);
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& why) const;
  // Checks a config (a derived copy: the one a run will use) as if it sat at `key`.
  template <class T>
  void CheckAt(const std::string& key, const T& config) const {
    Walk(Join(key), const_cast<T&>(config), Rule());
  }

  const std::string& where() const { return where_; }
  // The full key path of `key` below this struct.
  std::string Join(const std::string& key) const {
    return key.empty() ? path_ : path_.empty() ? key : path_ + "." + key;
  }

 private:
  template <class T, class = void>
  struct HasCheck : std::false_type {};
  template <class T>
  struct HasCheck<T, std::void_t<decltype(std::declval<const T&>().Check(std::declval<ConfigChecker*>()))>>
      : std::true_type {};

  template <class T>
  void Walk(const std::string& path, T& v, const Rule& rule) const {
    if constexpr (std::is_same_v<T, bool>) {
    } else if constexpr (std::is_arithmetic_v<T>) {
      if constexpr (std::is_floating_point_v<T>)
        if (!std::isfinite(v)) Throw(path, "must be a finite number" + When(rule) + ", got " + Number(v));
      if (rule.HasRange() && !rule.Contains(static_cast<double>(v)))
        Throw(path, "must be " + rule.RangeText() + When(rule) + ", got " + Number(v));
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (rule.required && v.empty()) Throw(path, "is required" + When(rule) + Hint(rule));
      if (!rule.one_of.empty() && !IsOneOf(v, rule.one_of)) Throw(path, InvalidValueText(v, rule.one_of));
    } else if constexpr (IsVector<T>::value) {
      if (rule.required && v.empty()) Throw(path, "needs at least one entry" + When(rule) + Hint(rule));
      Rule each = rule;
      each.required = false;  // the list's, not its entries'
      for (std::size_t i = 0; i < v.size(); ++i) {
        typename T::value_type& item = v[i];  // (no std::vector<bool> among configs)
        Walk(path + "[" + std::to_string(i) + "]", item, each);
      }
    } else {
      ConfigChecker sub(where_, path);
      v.Serialize(&sub);
      if constexpr (HasCheck<T>::value) v.Check(&sub);
    }
  }

  template <class T>
  static std::string Number(T v) {
    if constexpr (std::is_floating_point_v<T>) return ConfigNumber(v);
    return std::to_string(v);
  }
  static std::string When(const Rule& r) { return r.when.empty() ? "" : " when " + r.when; }
  static std::string Hint(const Rule& r) { return r.hint.empty() ? "" : " (" + r.hint + ")"; }
  static bool IsOneOf(const std::string& v, const std::vector<std::string>& valid);
  [[noreturn]] void Throw(const std::string& path, const std::string& why) const;

  std::string where_;
  std::string path_;
};

// Checks `config` as it sits at `root` ("model", "data", "train", "eval"; "" for a whole run
// file), naming `where` (the file, or what it came from) in errors.
template <class T>
void CheckConfig(const T& config, const std::string& where, const std::string& root) {
  ConfigChecker(where, "").CheckAt(root, config);
}

// Loads a YAML file (or one top-level key of it when `key` is non-empty) into `config`.
template <class T>
void LoadYamlFile(const std::string& file, const std::string& key, T* config);

// Reads `config` from an in-memory YAML string; `origin` names it in errors.
// Parses YAML text; a syntax error or a key given twice in one map is a UserError naming
// `origin`, the key path and the lines.
YAML::Node ParseYaml(const std::string& text, const std::string& origin);

template <class T>
void LoadYamlString(const std::string& text, const std::string& origin, T* config) {
  YAML::Node root = ParseYaml(text, origin);
  if (!root.IsMap()) throw UserError(origin + ": expected a YAML map at the top level");
  YamlReader reader(root, origin, "");
  config->Serialize(&reader);
  reader.CheckNoUnknownKeys();
}

// `--set key.path=value`: sets root[key][path] = value (parsed as YAML: numbers, lists and
// maps work), creating maps on the way. Applied before reading, so overrides go through the
// same strict validation as the file.
void ApplyYamlOverride(YAML::Node root, const std::string& spec);

// Parses a whole file into a node, with the path in every error.
YAML::Node LoadYamlNode(const std::string& file);

template <class T>
void LoadYamlFile(const std::string& file, const std::string& key, T* config) {
  YAML::Node root = LoadYamlNode(file);
  if (!key.empty()) {
    if (!root[key]) throw UserError(file + ": missing top-level key '" + key + "'");
    root = root[key];
  }
  if (!root.IsMap()) throw UserError(file + ": expected a YAML map" + (key.empty() ? "" : " at '" + key + "'"));
  YamlReader reader(root, file, key);
  config->Serialize(&reader);
  reader.CheckNoUnknownKeys();
}

template <class T>
std::string ToYaml(const T& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  YamlWriter writer(&out);
  const_cast<T&>(config).Serialize(&writer);
  out << YAML::EndMap;
  return out.c_str();
}

}  // namespace plex
