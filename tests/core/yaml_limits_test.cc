// The guards every YAML file and --set value passes before a reader walks it (CheckYamlTree,
// LoadYamlFile, ApplyOverride) and the reader's own refusals of empty and non-finite values.
// These inputs crashed (stack overflow) or hung (minutes) the readers: the test binary runs under
// a ctest TIMEOUT, so a regression shows as a failure, not as a stuck suite.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/options.h"

namespace cb {
namespace {

namespace fs = std::filesystem;

struct Leaf {
  double duration_s = 10.0;
  std::string world = "worlds/a.yaml";
  Eigen::Vector3d p = Eigen::Vector3d(1, 2, 3);
  template <class V>
  void Visit(V& v) {
    v("duration_s", duration_s, "duration (s)", Check::Positive());
    v("world", world, "world file");
    v("p", p, "position (m)");
  }
};

struct Root {
  Leaf mission;
  std::string name = "x";
  template <class V>
  void Visit(V& v) {
    v("mission", mission, "block");
    v("name", name, "name");
  }
};

fs::path WriteTemp(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "core";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string LoadError(const std::string& name, const std::string& text) {
  const fs::path p = WriteTemp(name, text);
  try {
    LoadYamlFile(p.string());
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p.string()) << e.what();
    return e.what();
  }
  return "";
}

std::string ReadError(const std::string& yaml) {
  Root r;
  try {
    YamlReader::ReadInto(YAML::Load(yaml), "t.yaml", "", r);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlLimits, RecursiveAliasesAreRefusedNotFollowedForever) {
  for (const char* text :
       {"a: &a {b: *a}\n", "foo: &a [*a]\n", "x: &a {y: [1, {z: *a}]}\n", "mission: &m {duration_s: 5, world: *m}\n"}) {
    const std::string e = LoadError("recursive.yaml", text);
    EXPECT_NE(e.find("recursive alias"), std::string::npos) << text << " -> " << e;
  }
}

TEST(YamlLimits, BillionLaughsIsRefusedBeforeExpanding) {
  // Ten levels of ten aliases each: 10^10 nodes once expanded, a few hundred bytes of text.
  std::string text = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    const std::string p = "*l" + std::to_string(i - 1);
    text += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) text += (k ? ", " : "") + p;
    text += "]\n";
  }
  const std::string e = LoadError("laughs.yaml", text);
  EXPECT_NE(e.find("expands to more than"), std::string::npos) << e;
  // The same through --set, as one flow list.
  std::string flow = "[&l0 [x, x, x, x, x, x, x, x, x, x]";
  for (int i = 1; i <= 10; ++i) {
    flow += ", &l" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) flow += std::string(k ? ", " : "") + "*l" + std::to_string(i - 1);
    flow += "]";
  }
  flow += "]";
  YAML::Node root(YAML::NodeType::Map);
  try {
    ApplyOverride(root, "name=" + flow, "--set");
    ADD_FAILURE() << "billion laughs accepted through --set";
  } catch (const InputError& e2) {
    EXPECT_EQ(e2.key().rfind("name", 0), 0u) << e2.what();
    EXPECT_NE(std::string(e2.what()).find("expands to more than"), std::string::npos) << e2.what();
  }
}

TEST(YamlLimits, AliasesThatShareATreeAreStillRead) {
  // An alias used twice is not a cycle: it reads like the text written out twice.
  const fs::path p = WriteTemp("shared.yaml", "base: &b {duration_s: 5}\nmission: *b\nname: y\n");
  const YAML::Node n = LoadYamlFile(p.string());
  EXPECT_EQ(n["mission"]["duration_s"].as<double>(), 5.0);
}

TEST(YamlLimits, DeepNestingIsRefused) {
  std::string text = "a: ";
  for (int i = 0; i < 200; ++i) text += "[";
  for (int i = 0; i < 200; ++i) text += "]";
  text += "\n";
  EXPECT_NE(LoadError("deep.yaml", text).find("nested deeper than"), std::string::npos);
}

TEST(YamlLimits, DuplicateKeysAreRefusedAtEveryLevelNamingTheKey) {
  std::string e = LoadError("dup_top.yaml", "mission: {duration_s: 5}\nname: a\nmission: {duration_s: 9}\n");
  EXPECT_NE(e.find("key 'mission'"), std::string::npos) << e;
  EXPECT_NE(e.find("given twice"), std::string::npos) << e;
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  e = LoadError("dup_nested.yaml", "mission:\n  duration_s: 5\n  world: w.yaml\n  duration_s: 9\n");
  EXPECT_NE(e.find("key 'mission.duration_s'"), std::string::npos) << e;
  e = LoadError("dup_list.yaml", "l: [{a: 1, a: 2}]\n");
  EXPECT_NE(e.find("key 'l[0].a'"), std::string::npos) << e;
  // The same key in two different mappings is fine.
  EXPECT_EQ(LoadError("dup_ok.yaml", "a: {x: 1}\nb: {x: 2}\n"), "");
}

TEST(YamlLimits, TextThatIsNotUtf8IsRefusedNamingTheKey) {
  // Well-formed (RFC 3629): two-, three- and four-byte forms, the largest code point U+10FFFF.
  for (const char* ok : {"w\xc3\x98rsted", "\xe2\x82\xac", "\xf0\x9f\xa6\x87", "\xf4\x8f\xbf\xbf"})
    EXPECT_EQ(LoadError("utf8_ok.yaml", std::string("mission: {world: \"") + ok + "\"}\n"), "") << ok;
  // Ill-formed: a byte no UTF-8 sequence starts with, an overlong '/', an overlong three-byte
  // form, a surrogate (U+D800), a code point above U+10FFFF, a lone continuation byte, a sequence
  // cut short by the closing quote.
  for (const char* bad :
       {"\xf5\x80\x80\x80", "\xc0\xaf", "\xe0\x80\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\x80", "\xe2\x82"}) {
    const std::string e = LoadError("utf8_bad.yaml", std::string("mission: {world: \"a") + bad + "\"}\n");
    EXPECT_NE(e.find("key 'mission.world'"), std::string::npos) << e;
    EXPECT_NE(e.find("not UTF-8"), std::string::npos) << e;
  }
  const std::string e = LoadError("utf8_key.yaml", "mission: {\"w\xff\": 1}\n");
  EXPECT_NE(e.find("key 'mission'"), std::string::npos) << e;
  EXPECT_NE(e.find("a key that is not UTF-8"), std::string::npos) << e;
}

TEST(YamlLimits, AStrayCommaIsMalformedNotAnEndlessStreamOfEmptyDocuments) {
  // yaml-cpp's own LoadAll never returns on these (jbeder/yaml-cpp#1040); ctest's timeout is the
  // limit that would catch a regression.
  for (const char* text : {",\n", "\"x\",\n", "# comment\n,orld: a\n"}) {
    const std::string e = LoadError("comma.yaml", text);
    EXPECT_NE(e.find("malformed YAML"), std::string::npos) << text << " -> " << e;
  }
  EXPECT_NE(LoadError("comma_line.yaml", "# comment\n,orld: a\n").find("line 2, column 1"), std::string::npos);
  // A comma inside a flow list or mapping, or inside a scalar, is YAML.
  EXPECT_EQ(LoadError("comma_ok.yaml", "a: [1, 2]\nb: {c: 1, d: 2}\ne: x, y\n"), "");
}

TEST(YamlLimits, ASecondDocumentIsRefused) {
  const std::string e = LoadError("two.yaml", "name: a\n---\nname: b\n");
  EXPECT_NE(e.find("2 YAML documents"), std::string::npos) << e;
  EXPECT_EQ(LoadError("one.yaml", "---\nname: a\n"), "");  // one document with its marker
  EXPECT_EQ(LoadError("one_end.yaml", "name: a\n...\n"), "");
}

TEST(YamlLimits, ADirectoryOrAnOversizedFileIsRefusedNamingIt) {
  const fs::path dir = fs::path(CAVEBENCH_BINARY_DIR) / "test_tmp" / "core" / "a_dir.yaml";
  fs::create_directories(dir);
  try {
    LoadYamlFile(dir.string());
    ADD_FAILURE() << "a directory loaded";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.string());
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
  // A list over the size limit: refused by size, before parsing.
  std::string big = "l: [";
  big.reserve(kMaxYamlFileBytes + 64);
  while (big.size() <= kMaxYamlFileBytes) big += "123456789, ";
  big += "0]\n";
  EXPECT_NE(LoadError("big.yaml", big).find("limited to"), std::string::npos);
}

TEST(YamlLimits, EmptyValuesAreErrorsNotDefaults) {
  EXPECT_NE(ReadError("mission: {world: }\n").find("key 'mission.world': empty value"), std::string::npos);
  EXPECT_NE(ReadError("mission:\n  world:\n").find("empty value"), std::string::npos);
  EXPECT_NE(ReadError("name: ~\n").find("key 'name': empty value"), std::string::npos);
  EXPECT_NE(ReadError("mission:\nname: a\n").find("key 'mission': empty value"), std::string::npos);
  YAML::Node root(YAML::NodeType::Map);
  try {
    ApplyOverride(root, "mission.world=", "--set");
    ADD_FAILURE() << "--set key= accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "mission.world");
    EXPECT_NE(std::string(e.what()).find("empty value"), std::string::npos);
  }
  // A key left out keeps its default.
  Root r;
  YamlReader::ReadInto(YAML::Load("name: b\n"), "t.yaml", "", r);
  EXPECT_EQ(r.mission.world, "worlds/a.yaml");
}

TEST(YamlLimits, NonFiniteNumbersAreRefusedWhateverTheCheck) {
  for (const char* v : {".inf", "-.inf", ".nan", ".Inf", ".NaN"}) {
    EXPECT_NE(ReadError(std::string("mission: {duration_s: ") + v + "}\n").find("expected a finite number"),
              std::string::npos)
        << v;
    EXPECT_NE(ReadError(std::string("mission: {p: [0, ") + v + ", 1]}\n").find("key 'mission.p[1]'"), std::string::npos)
        << v;
  }
  EXPECT_EQ(ReadError("mission: {duration_s: 1e300, p: [-1e9, 0, 1]}\n"), "");
}

TEST(YamlLimits, ShortestNumberTextReadsBackTheSameDouble) {
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(30.0), "30");
  EXPECT_EQ(FormatShortest(-2.5e-7), "-2.5e-07");
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20000; ++i) {
    uint64_t bits = rng();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    if (!std::isfinite(x)) continue;
    const std::string s = FormatShortest(x);
    // Read back the way the scenario reader reads numbers (yaml-cpp, a stream).
    EXPECT_EQ(YAML::Load(s).as<double>(), x) << s;
    // Shortest: one digit fewer does not read back (checked against printf with %.*g). A whole
    // number may be printed in full ("3119828782882825216", fewer characters than its exponent
    // form): only the forms with a fraction or an exponent are checked digit by digit.
    if (s.find_first_of(".e") == std::string::npos) continue;
    int digits = 0;  // significant digits: leading zeros do not count
    bool leading = true;
    for (char c : s.substr(0, s.find('e'))) {
      if (c < '0' || c > '9') continue;
      if (leading && c == '0') continue;
      leading = false;
      ++digits;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", std::max(1, digits - 1), x);
    if (digits > 1) EXPECT_NE(std::strtod(buf, nullptr), x) << s << " vs " << buf;
  }
  // The option list shows defaults that way.
  const auto docs = OptionLister::List(Root{});
  for (const auto& d : docs)
    if (d.key == "mission.p") EXPECT_EQ(d.default_value, "[1, 2, 3]");
}

}  // namespace
}  // namespace cb
