#include "plex/core/config.h"

#include <gtest/gtest.h>

#include "plex/models/config.h"

namespace plex {
namespace {

using models::ModelConfig;

TEST(Config, ReadsNestedFieldsAndKeepsDefaults) {
  ModelConfig c;
  LoadYamlString("hidden: 64\nplanner: {layers: 2, position: absolute}\n", "t.yaml", &c);
  EXPECT_EQ(c.hidden, 64);
  EXPECT_EQ(c.planner.layers, 2);
  EXPECT_EQ(c.planner.position, "absolute");
  EXPECT_EQ(c.executor.layers, 3);  // default kept
}

TEST(Config, UnknownKeyIsAnErrorNamingFileAndPath) {
  ModelConfig c;
  try {
    LoadYamlString("planner: {layerz: 2}\n", "t.yaml", &c);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("planner.layerz"), std::string::npos) << e.what();
  }
}

TEST(Config, WrongTypeAndInvalidEnumAreErrors) {
  ModelConfig c;
  EXPECT_THROW(LoadYamlString("hidden: abc\n", "t.yaml", &c), UserError);
  EXPECT_THROW(LoadYamlString("planner: {position: rotary}\n", "t.yaml", &c), UserError);
  EXPECT_THROW(LoadYamlString("masked: proprio\n", "t.yaml", &c), UserError);  // not a list
}

TEST(Config, ValidateRejectsOutOfRange) {
  ModelConfig c;
  c.hidden = 30;
  c.planner.heads = 4;  // 30 % 4 != 0
  EXPECT_THROW(c.Validate("x.yaml"), UserError);
  ModelConfig d;
  d.executor.context = 7;  // does not divide 30
  EXPECT_THROW(d.Validate("x.yaml"), UserError);
}

TEST(Config, WriteThenReadIsIdentity) {
  ModelConfig c;
  c.hidden = 96;
  c.masked = {"action"};
  c.planner.position = "global";
  const std::string text = ToYaml(c);
  ModelConfig d;
  LoadYamlString(text, "roundtrip", &d);
  EXPECT_EQ(ToYaml(d), text);
  EXPECT_EQ(d.hidden, 96);
  EXPECT_EQ(d.masked, std::vector<std::string>{"action"});
}

// yaml-cpp keeps both entries of a repeated key and finds the first; PyYAML keeps the last.
TEST(Config, ADuplicateKeyIsAnErrorNamingThePathAndLines) {
  ModelConfig c;
  try {
    LoadYamlString("hidden: 64\nplanner:\n  layers: 2\n  layers: 3\n", "t.yaml", &c);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml: key 'planner.layers': given twice (lines 3 and 4)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadYamlString("hidden: 64\nhidden: 32\n", "t.yaml", &c), UserError);
  // in a --set value too
  YAML::Node root = YAML::Load("model: {}");
  EXPECT_THROW(ApplyYamlOverride(root, "model.planner={layers: 1, layers: 2}"), UserError);
}

struct KeysConfig {
  std::vector<std::string> keys;
  template <class A>
  void Serialize(A* a) {
    a->Visit("keys", &keys, NonEmptyList{});
  }
};

TEST(Config, AnEmptyListWhereTheDefaultIsMeantIsAnError) {
  KeysConfig k;
  LoadYamlString("{}", "t.yaml", &k);  // absent: the default
  EXPECT_TRUE(k.keys.empty());
  try {
    LoadYamlString("keys: []\n", "t.yaml", &k);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'keys': an empty list"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace plex
