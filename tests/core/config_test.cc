#include "plex/core/config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "plex/models/config.h"
#include "tests/error_of.h"
#include "tests/temp_dir.h"

namespace plex {
namespace {

using models::ModelConfig;
using testing::ErrorOf;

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

// ---- rules declared beside the fields, checked by ConfigChecker ------------------------------

struct InnerConfig {
  int count = 1;
  double fraction = 0.5;
  std::string name = "x";
  std::vector<int> sizes{1, 2};
  std::vector<std::string> tags;
  int low = 0, high = 1;  // low <= high (Check)
  template <class A>
  void Serialize(A* a) {
    a->Visit("count", &count, AtLeast(1));
    a->Visit("fraction", &fraction, Above(0) & AtMost(1));
    a->Visit("name", &name, Required("what to call it"));
    a->Visit("sizes", &sizes, Required() & AtLeast(1));
    a->Visit("tags", &tags, OneOf({"a", "b"}));
    a->Visit("low", &low);
    a->Visit("high", &high);
  }
  void Check(ConfigChecker* c) const {
    c->Expect(low <= high, "high", "must be >= low=" + std::to_string(low) + ", got " + std::to_string(high));
  }
};

struct OuterConfig {
  std::string kind = "one";
  InnerConfig first;
  InnerConfig second;
  std::vector<InnerConfig> more;
  int extra = 0;
  template <class A>
  void Serialize(A* a) {
    a->Visit("kind", &kind, {"one", "two"});
    a->Visit("first", &first);
    a->Visit("second", &second, CheckedIf(kind == "two"));
    a->Visit("more", &more);
    a->Visit("extra", &extra, CheckedIf(kind == "two", "kind = two") & AtLeast(1));
  }
};

TEST(ConfigRules, AViolationInANestedStructNamesTheFullPathTheRuleAndTheValue) {
  OuterConfig c;
  c.first.count = 0;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "run.yaml", "exp"); }),
            "run.yaml: key 'exp.first.count': must be >= 1, got 0");
  c = OuterConfig();
  c.first.fraction = 1.5;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "run.yaml", ""); }),
            "run.yaml: key 'first.fraction': must be in (0, 1], got 1.5");
  c = OuterConfig();
  c.more.resize(2);
  c.more[1].sizes = {3, 0};  // a list's number rule applies to every entry
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", "exp"); }), "f: key 'exp.more[1].sizes[1]': must be >= 1, got 0");
  c = OuterConfig();
  c.first.sizes.clear();
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'first.sizes': needs at least one entry");
  c = OuterConfig();
  c.first.name.clear();
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'first.name': is required (what to call it)");
  c = OuterConfig();
  c.first.tags = {"a", "c"};
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'first.tags[1]': invalid value 'c' (valid: a | b)");
  c = OuterConfig();
  c.kind = "three";  // a string's own list is checked here too (a config built in code)
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'kind': invalid value 'three' (valid: one | two)");
  c = OuterConfig();
  c.first.fraction = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'first.fraction': must be a finite number, got inf");
}

TEST(ConfigRules, CheckedIfSkipsWhatTheChosenKindDoesNotUse) {
  OuterConfig c;
  c.second.count = 0;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "(no error)");
  c.kind = "two";
  c.extra = 1;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'second.count': must be >= 1, got 0");
  c.second.count = 1;
  c.extra = 0;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'extra': must be >= 1 when kind = two, got 0");
}

TEST(ConfigRules, ACrossFieldCheckNamesItsFullPath) {
  OuterConfig c;
  c.more.resize(1);
  c.more[0].low = 5;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "run.yaml", "exp"); }),
            "run.yaml: key 'exp.more[0].high': must be >= low=5, got 1");
  ModelConfig m;
  m.hidden = 30;  // heads 4 do not divide it
  EXPECT_EQ(ErrorOf([&] { m.Validate("x.yaml"); }), "x.yaml: key 'model.planner.heads': must divide hidden=30, got 4");
  m = ModelConfig();
  m.obs.image.crop_size = 90;
  EXPECT_EQ(ErrorOf([&] { m.Validate("x.yaml"); }),
            "x.yaml: key 'model.obs.image.crop_size': must be <= image_size=84, got 90");
  m = ModelConfig();
  m.obs.image.trunk = "torchscript";
  EXPECT_EQ(ErrorOf([&] { m.Validate("x.yaml"); }),
            "x.yaml: key 'model.obs.image.torchscript_path': is required when trunk = torchscript");
}

TEST(ConfigRules, TheSameStructAtTwoRootsGetsTwoPaths) {
  OuterConfig c;
  c.first.count = 0;
  c.second = c.first;
  c.kind = "two";
  c.extra = 1;
  c.first.count = 1;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'second.count': must be >= 1, got 0");
  std::swap(c.first, c.second);
  EXPECT_EQ(ErrorOf([&] { CheckConfig(c, "f", ""); }), "f: key 'first.count': must be >= 1, got 0");
  // a model config in a run config, and the same one alone
  ModelConfig m;
  m.planner.layers = 0;
  EXPECT_EQ(ErrorOf([&] { CheckConfig(m, "run.yaml", "model"); }),
            "run.yaml: key 'model.planner.layers': must be >= 1, got 0");
  EXPECT_EQ(ErrorOf([&] { CheckConfig(m, "model.yaml", ""); }),
            "model.yaml: key 'planner.layers': must be >= 1, got 0");
  EXPECT_EQ(ErrorOf([&] { CheckConfig(m, "exp.yaml", "plex_model"); }),
            "exp.yaml: key 'plex_model.planner.layers': must be >= 1, got 0");
}

TEST(ConfigRules, LoadModelConfigNamesTheKeysAsTheFileSpellsThem) {
  testing::TempDir dir;
  std::ofstream(dir / "nested.yaml") << "model:\n  planner: {layers: 0}\n";
  std::ofstream(dir / "alone.yaml") << "planner: {layers: 0}\n";
  EXPECT_EQ(ErrorOf([&] { models::LoadModelConfig(dir / "nested.yaml"); }),
            dir / "nested.yaml" + ": key 'model.planner.layers': must be >= 1, got 0");
  EXPECT_EQ(ErrorOf([&] { models::LoadModelConfig(dir / "alone.yaml"); }),
            dir / "alone.yaml" + ": key 'planner.layers': must be >= 1, got 0");
}

TEST(ConfigRules, ValidConfigsPass) {
  EXPECT_NO_THROW(CheckConfig(OuterConfig(), "f", ""));
  EXPECT_NO_THROW(ModelConfig().Validate("x.yaml"));
  ModelConfig m;
  m.kind = "dt";
  m.executor.layers = 0;  // no executor in a DT: not checked, as before
  EXPECT_NO_THROW(m.Validate("x.yaml"));
  m = ModelConfig();
  m.obs.kind = "lowdim";
  m.obs.lowdim_dim = 7;
  m.obs.image.cameras.clear();  // no image encoder
  EXPECT_NO_THROW(m.Validate("x.yaml"));
  m.obs.lowdim_dim = 0;
  EXPECT_EQ(ErrorOf([&] { m.Validate("x.yaml"); }),
            "x.yaml: key 'model.obs.lowdim_dim': must be >= 1 when kind = lowdim, got 0");
  // the reader reads what the checker then rejects: reading only reads
  ModelConfig r;
  EXPECT_NO_THROW(LoadYamlString("planner: {layers: 0}\n", "t.yaml", &r));
  EXPECT_EQ(r.planner.layers, 0);
}

// The same fields without their rules: the rules change nothing that is written or read.
struct PlainInnerConfig {
  int count = 1;
  double fraction = 0.5;
  std::string name = "x";
  std::vector<int> sizes{1, 2};
  std::vector<std::string> tags;
  int low = 0, high = 1;
  template <class A>
  void Serialize(A* a) {
    a->Visit("count", &count);
    a->Visit("fraction", &fraction);
    a->Visit("name", &name);
    a->Visit("sizes", &sizes);
    a->Visit("tags", &tags);
    a->Visit("low", &low);
    a->Visit("high", &high);
  }
};

TEST(ConfigRules, TheWriterIgnoresRulesAndTheTextReadsBack) {
  InnerConfig c;
  c.count = 3;
  c.tags = {"b"};
  PlainInnerConfig p;
  p.count = 3;
  p.tags = {"b"};
  EXPECT_EQ(ToYaml(c), ToYaml(p));
  EXPECT_EQ(ToYaml(c), "count: 3\nfraction: 0.5\nname: x\nsizes: [1, 2]\ntags: [b]\nlow: 0\nhigh: 1");
  InnerConfig d;
  LoadYamlString(ToYaml(c), "roundtrip", &d);
  EXPECT_EQ(ToYaml(d), ToYaml(c));
  // a whole model config, rules and all
  ModelConfig m;
  m.kind = "bc_rnn";
  m.planner.context = m.rnn.horizon;
  m.mlp_hidden = {8};
  ModelConfig back;
  LoadYamlString(ToYaml(m), "roundtrip", &back);
  EXPECT_EQ(ToYaml(back), ToYaml(m));
  EXPECT_NO_THROW(back.Validate("roundtrip"));
}

}  // namespace
}  // namespace plex
