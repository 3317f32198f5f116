#include "core/options.h"

#include <gtest/gtest.h>

#include "core/geometry.h"

namespace cb {
namespace {

struct Inner {
  double range_m = 30.0;
  int channels = 16;
  template <class V>
  void Visit(V& v) {
    v("range_m", range_m, "max range (m)", Check::Positive());
    v("channels", channels, "number of channels", Check::AtLeast(1));
  }
};

struct Outer {
  std::string name = "vlp16";
  bool enabled = true;
  Inner inner;
  std::vector<double> times = {100, 300};
  Eigen::Vector3d offset = Eigen::Vector3d(1, 2, 3);
  uint64_t seed = 1;
  template <class V>
  void Visit(V& v) {
    v("name", name, "model", Check::OneOf({"vlp16", "os1-64"}));
    v("enabled", enabled, "switch");
    v("inner", inner, "nested");
    v("times", times, "checkpoints (s)", Check::NonNegative());
    v("offset", offset, "offset (m)");
    v("seed", seed, "seed");
  }
};

Outer Read(const std::string& yaml) {
  Outer o;
  YamlReader::ReadInto(YAML::Load(yaml), "test.yaml", "", o);
  return o;
}

std::string ErrorOf(const std::string& yaml) {
  try {
    Read(yaml);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Options, MissingKeysKeepDefaults) {
  const Outer o = Read("name: os1-64\ninner: {channels: 64}\n");
  EXPECT_EQ(o.name, "os1-64");
  EXPECT_EQ(o.inner.channels, 64);
  EXPECT_DOUBLE_EQ(o.inner.range_m, 30.0);
  EXPECT_TRUE(o.enabled);
  EXPECT_EQ(o.times.size(), 2u);
}

TEST(Options, ReadsEveryType) {
  const Outer o = Read("enabled: false\ntimes: [1, 2.5]\noffset: [4, 5, 6]\nseed: 42\n");
  EXPECT_FALSE(o.enabled);
  ASSERT_EQ(o.times.size(), 2u);
  EXPECT_DOUBLE_EQ(o.times[1], 2.5);
  EXPECT_DOUBLE_EQ(o.offset.z(), 6.0);
  EXPECT_EQ(o.seed, 42u);
}

TEST(Options, UnknownKeyNamesFileAndDottedKey) {
  const std::string e = ErrorOf("inner: {chanels: 3}\n");
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("inner.chanels"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(Options, OutOfRangeAndWrongTypeAreErrors) {
  EXPECT_NE(ErrorOf("inner: {range_m: -1}\n").find("inner.range_m"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: {range_m: -1}\n").find("> 0"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: {channels: 0}\n").find(">= 1"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: {channels: 1.5}\n").find("an integer"), std::string::npos);
  EXPECT_NE(ErrorOf("name: hdl64\n").find("one of vlp16, os1-64"), std::string::npos);
  EXPECT_NE(ErrorOf("enabled: maybe\n").find("true or false"), std::string::npos);
  EXPECT_NE(ErrorOf("times: 3\n").find("expected a list"), std::string::npos);
  EXPECT_NE(ErrorOf("offset: [1, 2]\n").find("three numbers"), std::string::npos);
  EXPECT_NE(ErrorOf("seed: -4\n").find("non-negative"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: 5\n").find("mapping"), std::string::npos);
  EXPECT_NE(ErrorOf("inner: {range_m: .nan}\n").find("inner.range_m"), std::string::npos);
}

TEST(Options, WriteThenReadRoundTrips) {
  Outer o;
  o.name = "os1-64";
  o.inner.range_m = 12.5;
  o.times = {1, 2, 3};
  const YAML::Node n = YamlWriter::Write(o);
  Outer back;
  YamlReader::ReadInto(YAML::Load(ToYamlString(n)), "x", "", back);
  EXPECT_EQ(back.name, "os1-64");
  EXPECT_DOUBLE_EQ(back.inner.range_m, 12.5);
  EXPECT_EQ(back.times, o.times);
}

TEST(Options, DiffKeepsOnlyChangedLeaves) {
  Outer o;
  o.inner.channels = 64;
  const YAML::Node d = DiffNodes(YamlWriter::Write(o), YamlWriter::Write(Outer{}));
  ASSERT_TRUE(d.IsMap());
  EXPECT_EQ(d.size(), 1u);
  EXPECT_EQ(d["inner"]["channels"].as<int>(), 64);
  EXPECT_FALSE(d["inner"]["range_m"].IsDefined());
  EXPECT_TRUE(DiffNodes(YamlWriter::Write(Outer{}), YamlWriter::Write(Outer{})).IsNull());
}

TEST(Options, OverridesKeepTypesAndCreatePaths) {
  YAML::Node root = YAML::Load("inner: {range_m: 30}\n");
  ApplyOverride(root, "inner.channels=64", "--set");
  ApplyOverride(root, "times=[5, 6]", "--set");
  ApplyOverride(root, "name=os1-64", "--set");
  const Outer o = [&] {
    Outer x;
    YamlReader::ReadInto(root, "s.yaml", "", x);
    return x;
  }();
  EXPECT_EQ(o.inner.channels, 64);
  EXPECT_EQ(o.times, (std::vector<double>{5, 6}));
  EXPECT_EQ(o.name, "os1-64");
  EXPECT_THROW(ApplyOverride(root, "novalue", "--set"), InputError);
  EXPECT_THROW(ApplyOverride(root, "a..b=1", "--set"), InputError);
}

TEST(Options, ListerShowsDefaultsAndConstraints) {
  const auto docs = OptionLister::List(Outer{});
  bool found = false;
  for (const auto& d : docs)
    if (d.key == "inner.range_m") {
      found = true;
      EXPECT_EQ(d.default_value, "30");
      EXPECT_EQ(d.constraint, "a number > 0");
    }
  EXPECT_TRUE(found);
}

struct WithRaw {
  std::string path;
  RawYaml extra;
  template <class V>
  void Visit(V& v) {
    v("path", path, "a path");
    v("extra", extra, "passed on unread");
  }
};

TEST(Options, RawYamlIsPassedOnAsWrittenAndCopiesAsAValue) {
  WithRaw w;
  EXPECT_EQ(w.extra.text, "{}");
  YamlReader::ReadInto(YAML::Load("path: p\nextra: {b: [1, 2.5], a: {x: yes}, c: text}\n"), "t.yaml", "", w);
  // Any keys and nesting, unchecked: the same tree comes back.
  const YAML::Node n = w.extra.Node();
  ASSERT_TRUE(n.IsMap());
  EXPECT_EQ(n.size(), 3u);
  EXPECT_EQ(n["b"][1].as<double>(), 2.5);
  EXPECT_EQ(n["a"]["x"].Scalar(), "yes");
  EXPECT_EQ(n["c"].Scalar(), "text");
  // Written out as a mapping (not as a string), and read back to the same text.
  const YAML::Node out = YamlWriter::Write(w);
  ASSERT_TRUE(out["extra"].IsMap());
  WithRaw again;
  YamlReader::ReadInto(YAML::Load(ToYamlString(out)), "t.yaml", "", again);
  EXPECT_EQ(again.extra, w.extra);
  // A copy is independent of the original (a YAML::Node copy would share the tree).
  WithRaw copy = w;
  YamlReader::ReadInto(YAML::Load("extra: [3]"), "t.yaml", "", copy);
  EXPECT_EQ(w.extra.Node()["c"].Scalar(), "text");
  EXPECT_TRUE(copy.extra.Node().IsSequence());
  // Listed with its default.
  const auto docs = OptionLister::List(WithRaw{});
  ASSERT_EQ(docs.size(), 2u);
  EXPECT_EQ(docs[1].key, "extra");
  EXPECT_EQ(docs[1].default_value, "{}");
}

TEST(Options, MissingYamlFileIsInputError) {
  try {
    LoadYamlFile("/nonexistent/dir/x.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/x.yaml");
  }
}

TEST(Geometry, WrapAngleAndRotation) {
  EXPECT_NEAR(WrapAngle(3 * kPi), -kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(0.5), 0.5, 1e-12);
  const Mat3 R = RotationRPY(0, 0, kPi / 2);
  EXPECT_TRUE((R * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-12));
}

}  // namespace
}  // namespace cb
