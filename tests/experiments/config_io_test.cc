#include "experiments/config_io.h"

#include <gtest/gtest.h>

namespace canopy::experiments {
namespace {

struct Inner {
  double gain = 1.0;
  int count = 3;
  void Validate() const {
    if (gain > 10.0 * count) throw std::invalid_argument("gain: must not exceed 10 x count");
  }
};

struct Outer {
  std::string mode = "a";
  bool flag = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points;
  Inner inner;
};

template <class V>
void VisitFields(V& v, Inner& c) {
  v.Field("gain", c.gain, kPositive);
  v.Field("count", c.count, Range{1, 100});
}

template <class V>
void VisitFields(V& v, Outer& c) {
  v.Choice("mode", c.mode, {"a", "b"});
  v.Field("flag", c.flag);
  v.Field("point", c.point);
  v.Field("points", c.points);
  v.Section("inner", c.inner);
}

Outer Read(const std::string& text) {
  const YAML::Node root = YAML::Load(text);
  Outer o;
  YamlReader r(root, "f.yaml", "");
  VisitFields(r, o);
  r.Finish();
  return o;
}

void ExpectError(const std::string& text, const std::string& expected_prefix) {
  try {
    Read(text);
    FAIL() << "accepted:\n" << text;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(expected_prefix, 0), 0u)
        << "got: " << e.what() << "\nwanted prefix: " << expected_prefix;
  }
}

TEST(YamlReaderTest, ReadsValuesAndKeepsDefaults) {
  const Outer o = Read("mode: b\npoint: [1, 2, 3]\ninner:\n  gain: 2.5\n");
  EXPECT_EQ(o.mode, "b");
  EXPECT_FALSE(o.flag);
  EXPECT_EQ(o.point, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(o.inner.gain, 2.5);
  EXPECT_EQ(o.inner.count, 3);
}

TEST(YamlReaderTest, RepeatedKeysAreAnErrorAtTheSecond) {
  ExpectError("mode: a\nflag: true\nmode: b\n", "f.yaml:3: mode: duplicate key");
  ExpectError("inner:\n  gain: 1\n  gain: 2\n", "f.yaml:3: inner.gain: duplicate key");
  // A repeated section too: the second is not silently ignored.
  ExpectError("inner:\n  gain: 1\ninner:\n  count: 4\n", "f.yaml:3: inner: duplicate key");
  ExpectError("? [1, 2]\n: 3\n", "f.yaml:1: <root>: expected a plain key");
}

TEST(YamlReaderTest, NumbersAreDecimalAndUnquoted) {
  EXPECT_DOUBLE_EQ(Read("inner:\n  gain: 2.5e-1\n").inner.gain, 0.25);
  EXPECT_DOUBLE_EQ(Read("inner:\n  gain: .5\n").inner.gain, 0.5);
  EXPECT_DOUBLE_EQ(Read("inner:\n  gain: +3.\n").inner.gain, 3.0);
  EXPECT_EQ(Read("inner:\n  count: 10\n").inner.count, 10);
  ExpectError("inner:\n  count: 010\n",
              "f.yaml:2: inner.count: expected an integer in decimal, got '010'");
  ExpectError("inner:\n  count: 0x10\n", "f.yaml:2: inner.count: expected an integer");
  ExpectError("inner:\n  count: 0o10\n", "f.yaml:2: inner.count: expected an integer");
  ExpectError("inner:\n  count: \"3\"\n",
              "f.yaml:2: inner.count: expected an integer, got the string '3'");
  ExpectError("inner:\n  gain: 0x10\n", "f.yaml:2: inner.gain: expected a");
  ExpectError("inner:\n  gain: 010.5\n", "f.yaml:2: inner.gain: expected a number in decimal");
  ExpectError("inner:\n  gain: '3'\n",
              "f.yaml:2: inner.gain: expected a number, got the string '3'");
  ExpectError("inner:\n  gain: 1_000\n", "f.yaml:2: inner.gain: expected a");
  // Past a double's range: a number, too large.
  ExpectError("inner:\n  gain: 1.8e308\n", "f.yaml:2: inner.gain: value 1.8e308 out of range");
}

TEST(YamlReaderTest, MessagesShowLongOrControlValuesShortened) {
  const std::string huge(100000, '7');
  try {
    Read("inner:\n  count: " + huge + "\n");
    FAIL() << "accepted a 100 KB count";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_LT(what.size(), 200u) << what.substr(0, 300);
    EXPECT_NE(what.find("7777777777... (100000 bytes)"), std::string::npos) << what;
  }
  ExpectError("mode: \"a\\nb\\tc\\x01\"\n", "f.yaml:1: mode: 'a\\nb\\tc\\x01' is not one of");
}

TEST(YamlReaderTest, ErrorsNameFileLineAndKey) {
  ExpectError("mode: a\nbogus: 1\n", "f.yaml:2: bogus: unknown key");
  ExpectError("mode: c\n", "f.yaml:1: mode: 'c' is not one of: a, b");
  ExpectError("mode: a\ninner:\n  gain: -1\n", "f.yaml:3: inner.gain: value -1 out of range");
  ExpectError("inner:\n  gain: .nan\n", "f.yaml:2: inner.gain: must be finite");
  ExpectError("inner:\n  gain: fast\n", "f.yaml:2: inner.gain: expected a number");
  ExpectError("inner:\n  count: 2.5\n", "f.yaml:2: inner.count: expected an integer");
  ExpectError("inner:\n  typo: 2\n", "f.yaml:2: inner.typo: unknown key");
  ExpectError("flag: maybe\n", "f.yaml:1: flag: expected true or false");
  ExpectError("point: [1, 2]\n", "f.yaml:1: point: expected a list of 3 numbers");
  ExpectError("points: [[1, 2, 3], [4]]\n", "f.yaml:1: points: expected [x, y, z] at index 1");
  ExpectError("inner: 3\n", "f.yaml:1: inner: expected a map");
  // Cross-field checks of Validate() land on the section's line.
  ExpectError("mode: a\ninner:\n  gain: 50\n  count: 2\n", "f.yaml:3: inner: gain: must not exceed");
}

TEST(YamlWriterTest, WritesWhatTheReaderReadsBack) {
  Outer o;
  o.mode = "b";
  o.flag = true;
  o.point = Eigen::Vector3d(0.1, 1.0 / 3.0, -2.0);
  o.points = {{1, 2, 3}, {4, 5, 6}};
  o.inner.gain = 0.7;
  o.inner.count = 9;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  YamlWriter w(&out);
  VisitFields(w, o);
  out << YAML::EndMap;
  const Outer back = Read(out.c_str());
  EXPECT_EQ(back.mode, o.mode);
  EXPECT_EQ(back.flag, o.flag);
  EXPECT_EQ(back.point, o.point);
  EXPECT_EQ(back.points, o.points);
  EXPECT_EQ(back.inner.gain, o.inner.gain);
  EXPECT_EQ(back.inner.count, o.inner.count);
}

}  // namespace
}  // namespace canopy::experiments
