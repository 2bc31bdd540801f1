#include "experiments/flight_recorder.h"

#include <fmt/format.h>

#include <array>
#include <iterator>

namespace canopy::experiments {
namespace {

using Buffer = fmt::memory_buffer;

// One column of trajectory.csv: its name and how a sample writes it.
struct Field {
  const char* name;
  void (*write)(Buffer* out, const RecordStep& step, const UavSample& s);
};

void Fixed4(Buffer* out, double v) { fmt::format_to(std::back_inserter(*out), "{:.4f}", v); }
void G9(Buffer* out, double v) { fmt::format_to(std::back_inserter(*out), "{:.9g}", v); }
void G6(Buffer* out, double v) { fmt::format_to(std::back_inserter(*out), "{:.6g}", v); }
void Int(Buffer* out, int v) { fmt::format_to(std::back_inserter(*out), "{}", v); }

// The columns, in order. Readers (ParseTrajectoryCsv, scripts) rely on these names.
constexpr std::array<Field, 26> kFields = {{
    {"t", [](Buffer* o, const RecordStep& k, const UavSample&) { Fixed4(o, k.t); }},
    {"agent", [](Buffer* o, const RecordStep&, const UavSample& s) { Int(o, s.agent); }},
    {"px", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.p_W.x()); }},
    {"py", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.p_W.y()); }},
    {"pz", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.p_W.z()); }},
    {"vx", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.v_W.x()); }},
    {"vy", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.v_W.y()); }},
    {"vz", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.v_W.z()); }},
    {"qw", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.q_WB.w()); }},
    {"qx", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.q_WB.x()); }},
    {"qy", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.q_WB.y()); }},
    {"qz", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.q_WB.z()); }},
    {"wx", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.w_B.x()); }},
    {"wy", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.w_B.y()); }},
    {"wz", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.state.w_B.z()); }},
    {"rotor0_radps", [](Buffer* o, const RecordStep&, const UavSample& s) { G6(o, s.rotor_speed[0]); }},
    {"rotor1_radps", [](Buffer* o, const RecordStep&, const UavSample& s) { G6(o, s.rotor_speed[1]); }},
    {"rotor2_radps", [](Buffer* o, const RecordStep&, const UavSample& s) { G6(o, s.rotor_speed[2]); }},
    {"rotor3_radps", [](Buffer* o, const RecordStep&, const UavSample& s) { G6(o, s.rotor_speed[3]); }},
    {"ref_px", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.reference.p_W.x()); }},
    {"ref_py", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.reference.p_W.y()); }},
    {"ref_pz", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.reference.p_W.z()); }},
    {"ref_yaw", [](Buffer* o, const RecordStep&, const UavSample& s) { G9(o, s.reference.yaw); }},
    {"crashed", [](Buffer* o, const RecordStep&, const UavSample& s) { Int(o, s.crashed ? 1 : 0); }},
    {"e_dist", [](Buffer* o, const RecordStep& k, const UavSample&) { G6(o, k.e_dist); }},
    {"fov_overlap_rate", [](Buffer* o, const RecordStep& k, const UavSample&) { G6(o, k.fov_overlap); }},
}};

}  // namespace

std::string FlightRecorder::Header() {
  std::string header;
  for (const Field& f : kFields) header += (header.empty() ? "" : ",") + std::string(f.name);
  return header;
}

FlightRecorder::FlightRecorder() : csv_(Header() + "\n") {}

void FlightRecorder::Add(RecordStep step) {
  for (const UavSample& s : step.uavs) {
    if (trails_.size() <= static_cast<size_t>(s.agent)) trails_.resize(static_cast<size_t>(s.agent) + 1);
    trails_[static_cast<size_t>(s.agent)].push_back(s.state.p_W);
  }
  steps_.push_back(std::move(step));
}

const std::string& FlightRecorder::csv() const {
  Buffer row;
  for (; csv_steps_ < steps_.size(); ++csv_steps_) {
    const RecordStep& step = steps_[csv_steps_];
    for (const UavSample& s : step.uavs) {
      row.clear();
      for (size_t f = 0; f < kFields.size(); ++f) {
        if (f > 0) row.push_back(',');
        kFields[f].write(&row, step, s);
      }
      row.push_back('\n');
      csv_.append(row.data(), row.size());
    }
  }
  return csv_;
}

}  // namespace canopy::experiments
