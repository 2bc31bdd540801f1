#include "experiments/flight_recorder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "experiments/flight_render.h"

namespace canopy::experiments {
namespace {

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  return cells;
}

RecordStep Step(double t, int num_uavs) {
  RecordStep step;
  step.t = t;
  step.e_dist = 0.125;
  step.fov_overlap = 0.5;
  for (int a = 0; a < num_uavs; ++a) {
    UavSample s;
    s.agent = a;
    s.state.p_W = Eigen::Vector3d(1.0 + a, -2.5, 3.0 + t);
    s.state.v_W = Eigen::Vector3d(0.5, 0.0, -0.25);
    s.rotor_speed = Eigen::Vector4d(400, 401, 402, 403);
    s.reference.p_W = s.state.p_W + Eigen::Vector3d(0.01, 0, 0);
    s.reference.yaw = 0.75;
    s.crashed = a == 1;
    step.uavs.push_back(s);
  }
  return step;
}

TEST(FlightRecorderTest, HeaderAndRowsComeFromOneFieldList) {
  FlightRecorder r;
  r.Add(Step(0.0, 2));
  r.Add(Step(0.02, 2));
  std::istringstream csv(r.csv());
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, FlightRecorder::Header());
  const std::vector<std::string> header = Split(line);
  ASSERT_EQ(header.size(), 26u);
  EXPECT_EQ(header.front(), "t");
  EXPECT_EQ(header.back(), "fov_overlap_rate");
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(Split(line).size(), header.size()) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(r.steps().size(), 2u);
  ASSERT_EQ(r.trails().size(), 2u);
  EXPECT_EQ(r.trails()[1].size(), 2u);
}

TEST(FlightRecorderTest, TheLogReadsBackToTheSamples) {
  FlightRecorder r;
  for (int k = 0; k < 3; ++k) r.Add(Step(0.02 * k, 3));
  const LoggedFlight f = ParseTrajectoryCsv(r.csv(), "trajectory.csv");
  ASSERT_EQ(f.times.size(), 3u);
  EXPECT_EQ(f.num_agents, 3);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_EQ(f.samples[k].size(), 3u);
    for (const LoggedSample& s : f.samples[k]) {
      const UavSample& in = r.steps()[k].uavs[static_cast<size_t>(s.agent)];
      EXPECT_LT((s.p_W - in.state.p_W).norm(), 1e-8);
      EXPECT_LT((s.ref_p_W - in.reference.p_W).norm(), 1e-8);
      EXPECT_EQ(s.crashed, in.crashed);
      EXPECT_DOUBLE_EQ(s.e_dist, 0.125);
      EXPECT_DOUBLE_EQ(s.overlap_rate, 0.5);
    }
  }
}

// Columns are found by name: a log with its columns in another order reads the same, and one
// without a column a reader needs is refused, naming it.
TEST(FlightRecorderTest, ColumnsAreReadByName) {
  FlightRecorder r;
  for (int k = 0; k < 2; ++k) r.Add(Step(0.02 * k, 2));
  std::vector<std::vector<std::string>> rows;
  {
    std::istringstream in(r.csv());
    for (std::string l; std::getline(in, l);) {
      std::vector<std::string> c;
      std::stringstream ls(l);
      for (std::string x; std::getline(ls, x, ',');) c.push_back(x);
      rows.push_back(c);
    }
  }
  auto text_of = [&](const std::vector<std::vector<std::string>>& table) {
    std::string text;
    for (const auto& c : table) {
      for (size_t i = 0; i < c.size(); ++i) text += (i ? "," : "") + c[i];
      text += "\n";
    }
    return text;
  };
  std::vector<std::vector<std::string>> reordered = rows;
  for (auto& c : reordered) std::reverse(c.begin() + 2, c.end());  // t and agent stay first
  const LoggedFlight a = ParseTrajectoryCsv(r.csv(), "trajectory.csv");
  const LoggedFlight b = ParseTrajectoryCsv(text_of(reordered), "trajectory.csv");
  ASSERT_EQ(a.times, b.times);
  for (size_t k = 0; k < a.samples.size(); ++k) {
    for (size_t i = 0; i < a.samples[k].size(); ++i) {
      const LoggedSample& x = a.samples[k][i];
      const LoggedSample& y = b.samples[k][i];
      EXPECT_EQ(x.p_W, y.p_W);
      EXPECT_EQ(x.v_W, y.v_W);
      EXPECT_EQ(x.ref_p_W, y.ref_p_W);
      EXPECT_EQ(x.q_WB.coeffs(), y.q_WB.coeffs());
      EXPECT_EQ(x.rotor_speed, y.rotor_speed);
      EXPECT_EQ(x.e_dist, y.e_dist);
      EXPECT_EQ(x.overlap_rate, y.overlap_rate);
    }
  }
  std::vector<std::vector<std::string>> without = rows;
  for (auto& c : without) c.erase(c.begin() + 9);  // qx
  try {
    ParseTrajectoryCsv(text_of(without), "trajectory.csv");
    ADD_FAILURE() << "a log without qx was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.csv:1: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no column qx"), std::string::npos) << e.what();
  }
}

// A damaged log is refused with its line and column, never drawn: NaN, inf and huge
// positions, a number with trailing garbage, a fractional UAV index, a zero quaternion, a
// crashed flag that is not 0/1, and time running backwards.
TEST(FlightRecorderTest, ADamagedLogIsRefusedWithItsLine) {
  FlightRecorder r;
  for (int k = 0; k < 2; ++k) r.Add(Step(0.02 * k, 2));
  const std::string good = r.csv();
  ASSERT_NO_THROW(ParseTrajectoryCsv(good, "trajectory.csv"));
  std::vector<std::string> lines;
  {
    std::istringstream in(good);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 5u);  // header, 2 steps x 2 UAVs
  auto cells_of = [](const std::string& l) {
    std::vector<std::string> c;
    std::stringstream ls(l);
    for (std::string x; std::getline(ls, x, ',');) c.push_back(x);
    return c;
  };
  const std::vector<std::string> header = cells_of(lines[0]);
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return size_t{0};
  };
  // File line `at` (4: the second step's first UAV) with `name` set to `value` must fail there.
  auto expect_refused_at = [&](size_t at, const std::string& name, const std::string& value) {
    std::vector<std::string> c = cells_of(lines[at - 1]);
    c[column(name)] = value;
    std::string row;
    for (size_t i = 0; i < c.size(); ++i) row += (i ? "," : "") + c[i];
    std::string text;
    for (size_t i = 0; i < lines.size(); ++i) text += (i == at - 1 ? row : lines[i]) + "\n";
    try {
      ParseTrajectoryCsv(text, "trajectory.csv");
      ADD_FAILURE() << name << " = " << value << " was accepted";
    } catch (const InputError& e) {
      const std::string where = "trajectory.csv:" + std::to_string(at) + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
    }
  };
  auto expect_refused = [&](const std::string& name, const std::string& value) {
    expect_refused_at(4, name, value);
  };
  for (const char* bad : {"nan", "inf", "-inf", "1e308", "1.5abc", "", "0x10"}) {
    expect_refused("px", bad);
  }
  expect_refused("t", "nan");
  expect_refused("t", "-0.01");
  expect_refused_at(5, "t", "0.01");  // after line 4's 0.02 s: time runs backwards
  expect_refused("agent", "0.5");
  expect_refused("agent", "-1");
  expect_refused("qw", "0");  // with qx = qy = qz = 0: a zero quaternion
  expect_refused("crashed", "0.5");
  expect_refused("rotor0_radps", "1e300");
}

}  // namespace
}  // namespace canopy::experiments
