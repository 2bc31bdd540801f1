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
  // A check of Validate() lands on the line of the key its message names.
  ExpectError("mode: a\ninner:\n  count: 2\n  gain: 50\n",
              "f.yaml:4: inner.gain: gain: must not exceed");
}

// What Probe::Validate() throws: a message in one of the forms the libraries use.
std::string probe_message;

struct Probe {
  double value = 0.0;
  void Validate() const { throw std::invalid_argument(probe_message); }
};
struct ProbeRoot {
  Probe probe;
};

template <class V>
void VisitFields(V& v, Probe& p) {
  for (const char* key :
       {"other", "inertia", "start", "esdf_max_distance", "particles", "yaw_points",
        "clearance_start_slack", "min_clearance", "brake_clearance", "not_written"}) {
    v.Field(key, p.value);
  }
}
template <class V>
void VisitFields(V& v, ProbeRoot& r) {
  v.Section("probe", r.probe);
}

// "line key" of the error for a Validate() that throws `message`.
std::string WhereProbeFails(const std::string& message) {
  probe_message = message;
  const YAML::Node root = YAML::Load(
      "probe:\n  other: 1\n  inertia: 1\n  start: 1\n  esdf_max_distance: 1\n  particles: 1\n"
      "  yaw_points: 1\n  clearance_start_slack: 1\n  min_clearance: 1\n  brake_clearance: 1\n");
  ProbeRoot r;
  YamlReader reader(root, "f.yaml", "");
  try {
    VisitFields(reader, r);
  } catch (const ScenarioError& e) {
    return std::to_string(e.line()) + " " + e.key();
  }
  return "accepted";
}

TEST(YamlReaderTest, ValidateErrorsNameTheKeyTheirMessageNames) {
  EXPECT_EQ(WhereProbeFails("QuadrotorParams::Validate: inertia_B[2] must be > 0, got 0"),
            "3 probe.inertia");
  EXPECT_EQ(WhereProbeFails("ForestParams: start/goal must be finite"), "4 probe.start");
  EXPECT_EQ(WhereProbeFails("EsdfParams.max_distance is invalid: 0"), "5 probe.esdf_max_distance");
  EXPECT_EQ(WhereProbeFails("Validate: num_particles must be >= 1, got 0"), "6 probe.particles");
  EXPECT_EQ(WhereProbeFails("AutopilotParams: yaw_plan_points = 0 must be >= 1"),
            "7 probe.yaw_points");
  EXPECT_EQ(WhereProbeFails("FormationPlannerParams::Validate: clearance.start_slack = -1"),
            "8 probe.clearance_start_slack");
  EXPECT_EQ(WhereProbeFails("FormationPlannerParams::Validate: clearance.min_clearance = -1"),
            "9 probe.min_clearance");
  EXPECT_EQ(WhereProbeFails("AutopilotParams.safety: brake_clearance must be >= 0"),
            "10 probe.brake_clearance");
  // A key the map holds before one it leaves at its default; a named key it does not hold, and
  // a message that names no key, at the map's line.
  EXPECT_EQ(WhereProbeFails("Params: not_written must exceed min_clearance"),
            "9 probe.min_clearance");
  EXPECT_EQ(WhereProbeFails("Params: not_written must be > 0"), "2 probe.not_written");
  EXPECT_EQ(WhereProbeFails("Params: the clearance must stay below the limit"), "2 probe");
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
