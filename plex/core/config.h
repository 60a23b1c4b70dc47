// Strict YAML configs in the Drake style: a config is a plain struct with in-class defaults
// and one `template <class A> void Serialize(A* a)` that lists its fields once. The same
// list drives reading (unknown keys, wrong types and out-of-range values are errors that
// name the file and the full key path) and writing (the resolved config saved beside every
// checkpoint and export).
//
//   struct FooConfig {
//     int layers = 3;            // >= 1
//     std::string kind = "a";    // a | b
//     template <class A> void Serialize(A* a) {
//       a->Visit("layers", &layers);
//       a->Visit("kind", &kind, {"a", "b"});
//     }
//   };
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "plex/core/error.h"

namespace plex {

// Tag for a list field whose default is spelled by leaving the key out: an empty list given
// in the file is an error (else `[]` would silently mean the default).
struct NonEmptyList {};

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
