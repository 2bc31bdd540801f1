#include "experiments/scenario.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "common/angles.h"
#include "common/bounded_read.h"
#include "experiments/config_io.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {

// Where each bound of a scenario is checked: a library struct's invariants (what the struct
// itself accepts: > 0, in [0, 1), p_hit in (0.5, 1), max >= min) only by its Validate(), which
// YamlReader::Section runs on the section (the error names the key the message names); the
// scenario's own limits, which the library does not have (memory and time caps, the airframe
// envelope, what keeps step counts in an int), only by the ranges here, and only on the side
// that Validate() leaves open. Never both. Scenario-only structs (MissionSpec, RatesSpec, ...)
// have their ranges here; their Validate() checks what relates two fields.

// Coordinates of starts, goals and bounds: within 100 km of the origin (grid cell indices are
// ints, and a flight is tens of metres).
constexpr Range kPosition{-1e5, 1e5};

// Field visitors: one per struct, shared by reading and writing.

template <class V>
void VisitFields(V& v, world_gen::ForestParams& p) {
  // A forest up to 2 km across; dart throwing at most 1e7 attempts (seconds, not minutes).
  v.Field("area_min", p.area_min, Range{-1e3, 1e3});
  v.Field("area_max", p.area_max, Range{-1e3, 1e3});
  v.Field("num_trees", p.num_trees, AtMost(100000));
  v.Field("density", p.density, AtMost(10));
  v.Field("min_diameter", p.min_diameter);
  v.Field("max_diameter", p.max_diameter);
  v.Field("min_spacing", p.min_spacing);
  v.Field("min_gap", p.min_gap);
  v.Field("min_height", p.min_height);
  v.Field("max_height", p.max_height);
  v.Field("start", p.start_W, kPosition);
  v.Field("goal", p.goal_W, kPosition);
  v.Field("keep_out_radius", p.keep_out_radius);
  v.Field("margin", p.margin);
  v.Field("max_attempts", p.max_attempts, AtMost(1e7));
}

template <class V>
void VisitFields(V& v, world_gen::SharpCornerParams& p) {
  v.Field("corridor_width", p.corridor_width);
  v.Field("leg1_length", p.leg1_length);
  v.Field("leg2_length", p.leg2_length);
  v.Field("wall_height", p.wall_height);
  v.Field("wall_thickness", p.wall_thickness);
  v.Field("num_obstacles", p.num_obstacles, AtMost(1000));
  v.Field("obstacle_diameter", p.obstacle_diameter);
  v.Field("obstacle_zone", p.obstacle_zone);
  v.Field("flight_height", p.flight_height);
  v.Field("max_attempts", p.max_attempts, AtMost(1e7));
}

template <class V>
void VisitFields(V& v, world_gen::NarrowCorridorParams& p) {
  v.Field("corridor_width", p.corridor_width);
  v.Field("corridor_length", p.corridor_length);
  v.Field("funnel_width", p.funnel_width);
  v.Field("funnel_length", p.funnel_length);
  v.Field("wall_height", p.wall_height);
  v.Field("wall_thickness", p.wall_thickness);
  v.Field("num_trees", p.num_trees, AtMost(10000));
  v.Field("approach_length", p.approach_length);
  v.Field("flight_height", p.flight_height);
}

template <class V>
void VisitFields(V& v, world_gen::EmptyParams& p) {
  v.Field("bounds_min", p.bounds_min, kPosition);
  v.Field("bounds_max", p.bounds_max, kPosition);
  v.Field("start", p.start_W, kPosition);
  v.Field("goal", p.goal_W, kPosition);
}

template <class V>
void VisitFields(V& v, WorldSpec& w) {
  v.Enum("generator", w.generator, kWorldGeneratorNames);
  v.Field("file", w.file);
  v.Section("forest", w.forest);
  v.Section("sharp_corner", w.sharp_corner);
  v.Section("narrow_corridor", w.narrow_corridor);
  v.Section("empty", w.empty);
}

template <class V>
void VisitFields(V& v, vehicles::QuadrotorParams& p) {
  // The airframe envelope, from a 1 g micro quadrotor to a 1 t one (the presets sit well inside
  // every range): its lower bounds are tighter than QuadrotorParams' > 0 on purpose; where the
  // library's bound is the envelope's own (min_speed_rpm, linear_drag >= 0), only the upper.
  v.Field("mass", p.mass, Range{1e-3, 1e3});
  v.Field("inertia", p.inertia_B, Range{1e-9, 1e4});
  v.Field("arm_length", p.arm_length, Range{1e-3, 10.0});
  v.Field("thrust_coefficient_rpm", p.thrust_coefficient_rpm, Range{1e-15, 1.0});
  v.Field("torque_coefficient_rpm", p.torque_coefficient_rpm, Range{1e-17, 1.0});
  v.Field("min_speed_rpm", p.min_speed_rpm, AtMost(1e6));
  v.Field("max_speed_rpm", p.max_speed_rpm, Range{1.0, 1e6});
  v.Field("motor_time_constant", p.motor_time_constant, Range{1e-4, 10.0});
  v.Field("linear_drag", p.linear_drag_B, AtMost(1e3));
  v.Field("collision_radius", p.collision_radius, Range{1e-3, 5.0});
  v.Field("collision_height", p.collision_height, Range{1e-3, 5.0});
}

template <class V>
void VisitFields(V& v, VehicleSpec& s) {
  v.Enum("preset", s.preset, kVehiclePresetNames);
  if constexpr (V::kReading) {
    if (v.Has("preset")) {
      s.params = s.preset == VehiclePreset::kCrazyflie2x ? vehicles::QuadrotorParams::Crazyflie2x()
                                                         : vehicles::QuadrotorParams::Default980g();
    }
  }
  v.Enum("dynamics", s.dynamics, kVehicleDynamicsNames);
  v.Section("overrides", s.params);
}

template <class V>
void VisitFields(V& v, ReferenceSpec& r) {
  v.Enum("type", r.type, kReferenceTypeNames);
  v.Field("step_size", r.step_size);
  v.Field("step_time", r.step_time, kNonNegative);
  // ReferenceSpec::Validate() (the check ReferenceTrajectory relies on) says radius > 0 for the
  // shapes that have one.
  v.Field("radius", r.radius);
  v.Field("peak_speed", r.peak_speed, kPositive);
  v.Field("yaw_rate", r.yaw_rate, Range{-20, 20});
}

template <class V>
void VisitFields(V& v, FormationSpec& f) {
  v.Enum("shape", f.shape, kFormationShapeNames);
  v.Field("points", f.points, Range{-1e3, 1e3});
  v.Field("count", f.count, Range{0, 64});
  v.Field("rows", f.rows, Range{0, 64});
  v.Field("columns", f.columns, Range{0, 64});
  v.Field("spacing", f.spacing, Range{0.01, 100.0});
  // From a formation of a few centimetres to one tens of metres across.
  v.Field("scale", f.scale, Range{0.01, 100.0});
}

template <class V>
void VisitFields(V& v, MissionSpec& m) {
  v.Enum("mode", m.mode, kMissionModeNames);
  v.Field("num_uavs", m.num_uavs, Range{1, 64});
  v.Field("spacing", m.spacing, kPositive);
  v.Section("reference", m.reference);
  v.Field("takeoff", m.takeoff);
  v.Field("goal_radius", m.goal_radius, kPositive);
  v.Field("time_limit_s", m.time_limit_s, Range{1e-3, 1e5});
}

template <class V>
void VisitFields(V& v, vehicles::DepthCameraParams& c) {
  v.Field("fov_deg", c.fov_deg);
  v.Field("width_px", c.width_px);
  v.Field("height_px", c.height_px);
  // Rays of at most 100 m; at least 0.1 frames a second, so that the physics steps between two
  // frames (physics_hz / rate_hz) fit an int.
  v.Field("max_range", c.max_range, AtMost(100.0));
  v.Field("rate_hz", c.rate_hz, Range{0.1, 1000});
  v.Field("noise_stddev_per_m2", c.noise_stddev_per_m2);
  v.Field("dropout_probability", c.dropout_probability);
  v.Field("remove_ground", c.remove_ground);
  v.Field("ground_clearance", c.ground_clearance);
}

template <class V>
void VisitFields(V& v, vehicles::NetworkParams& n) {
  v.Field("latency_s", n.latency_s);
  v.Field("jitter_s", n.jitter_s);
  v.Field("loss_probability", n.loss_probability);
  v.Field("range_m", n.range_m);
}

template <class V>
void VisitFields(V& v, RatesSpec& r) {
  v.Field("physics_hz", r.physics_hz, Range{10, 100000});
  v.Field("control_hz", r.control_hz, Range{1, 100000});
  v.Field("record_hz", r.record_hz, Range{0.1, 10000});
}

template <class V>
void VisitFields(V& v, OutputsSpec& o) {
  v.Field("video", o.video);
  v.Field("video_fps", o.video_fps, Range{1, 240});
  v.Field("video_width", o.video_width, Range{64, 3840});
  v.Field("video_height", o.video_height, Range{64, 2160});
  v.Enum("view", o.view, kVideoViewNames);
  v.Field("topdown", o.topdown);
  v.Field("dump_map", o.dump_map);
  v.Field("plans", o.plans);
}

// Names of the onboard switches.
inline constexpr std::array<EnumName<planner::mapping::ShareMode>, 3> kShareModeNames = {{
    {"gmm", planner::mapping::ShareMode::kGmm},
    {"raw", planner::mapping::ShareMode::kRawCloud},
    {"none", planner::mapping::ShareMode::kNone},
}};
inline constexpr std::array<EnumName<planner::ConsensusMode>, 2> kConsensusModeNames = {{
    {"stgo", planner::ConsensusMode::kStgo},
    {"own", planner::ConsensusMode::kOwnResult},
}};
inline constexpr std::array<EnumName<planner::YawPolicy>, 2> kYawPolicyNames = {{
    {"dpso", planner::YawPolicy::kDpso},
    {"velocity", planner::YawPolicy::kVelocity},
}};

template <class V>
void VisitFields(V& v, planner::mapping::EmParams& p) {
  v.Field("points_per_component", p.points_per_component, AtMost(1e6));
  v.Field("max_components", p.max_components, AtMost(1024));
  v.Field("max_iterations", p.max_iterations, AtMost(10000));
  v.Field("relative_tolerance", p.relative_tolerance);
  v.Field("covariance_ridge", p.covariance_ridge);
}

template <class V>
void VisitFields(V& v, planner::mapping::OccupancyGridParams& p) {
  // Cells of at least 1 cm, so that size_m / resolution below fits an int, and at most 2 m.
  v.Field("resolution", p.resolution, Range{0.01, 2.0});
  Eigen::Vector3d size_m = p.size_cells.cast<double>() * p.resolution;
  v.Field("size_m", size_m, Range{0.2, 1000.0});
  if constexpr (V::kReading) {
    p.size_cells = (size_m / p.resolution).array().round().cast<int>().matrix();
    // Every UAV holds grids of this size: 2^24 cells (ten times the default window) at most.
    constexpr double kMaxCells = 16777216.0;
    const double cells = p.size_cells.cast<double>().prod();
    if (cells > kMaxCells) {
      v.Fail(v.At("size_m"), "size_m",
             fmt::format("{:.3g} cells at resolution {:g} m; at most {:.0f} (2^24)", cells,
                         p.resolution, kMaxCells));
    }
  }
  v.Field("p_hit", p.p_hit);
  v.Field("p_miss", p.p_miss);
  v.Field("p_min", p.p_min);
  v.Field("p_max", p.p_max);
  v.Field("p_occupied", p.p_occupied);
  v.Field("max_range", p.max_range);
  v.Field("hit_thickness", p.hit_thickness);
  v.Field("trunk_fill_max_radius", p.trunk_fill_max_radius);
  v.Field("miss_skip_distance", p.miss_skip_distance);
  v.Field("stop_at_cleared", p.stop_at_cleared);
}

template <class V>
void VisitFields(V& v, planner::formation::FormationCostWeights& w) {
  v.Field("formation", w.formation);
  v.Field("baseline", w.baseline);
  v.Field("smoothness", w.smoothness);
  v.Field("feasibility", w.feasibility);
  v.Field("obstacle", w.obstacle);
  v.Field("reciprocal", w.reciprocal);
  v.Field("end_point", w.end_point);
}

template <class V>
void VisitFields(V& v, planner::formation::FrontEndParams& p) {
  // A search grid of cells of at least 2 cm (memory and time go as 1 / resolution^2) and at
  // most 2 m; at most 1e8 expansions.
  v.Field("resolution", p.resolution, Range{0.02, 2.0});
  v.Field("shrink_scale", p.shrink_scale);
  v.Field("safety_margin", p.safety_margin);
  v.Field("max_expansions", p.max_expansions, AtMost(1e8));
  v.Field("max_path_length", p.max_path_length);
  v.Field("agent_clearance", p.agent_clearance);
  v.Field("narrow_cost", p.narrow_cost);
  v.Field("slot_clearance", p.slot_clearance);
  v.Field("column_spacing", p.column_spacing);
  v.Field("column_max_agents", p.column_max_agents, AtMost(1000));
  v.Field("waypoint_spacing", p.waypoint_spacing);
  v.Field("squeeze_window", p.squeeze_window);
  v.Field("prior_discount", p.prior_discount);
  v.Field("prior_radius", p.prior_radius);
  v.Field("detour_clearance", p.detour_clearance);
  v.Field("max_detour_ratio", p.max_detour_ratio);
}

template <class V>
void VisitFields(V& v, planner::active_sensing::YawCostWeights& w) {
  v.Field("overlap", w.overlap);
  v.Field("velocity", w.velocity);
  v.Field("perception", w.perception);
  v.Field("smoothness", w.smoothness);
  v.Field("transition_overlap", w.transition_overlap);
  v.Field("view_band", w.view_band);
  v.Field("view_margin", w.view_margin);
  v.Field("view_distance", w.view_distance);
}

// "mapping": sharing switches and the map parameters.
template <class V>
void VisitMapping(V& v, MappingSpec& spec, planner::mapping::MapBuilderParams& p) {
  v.Enum("share", p.share_mode, kShareModeNames);
  v.Field("share_rate_hz", spec.share_rate_hz, Range{0.01, 1000});
  v.Field("share_min_new_fraction", p.share_min_new_fraction);
  v.Field("share_keyframe_interval_s", p.share_keyframe_interval_s);
  // Voxels of at least 5 mm (the filter's memory goes as 1 / voxel_size^3) and at most 2 m.
  v.Field("voxel_size", p.voxel_size, Range{0.005, 2.0});
  v.Field("own_frames_raw", p.own_frames_raw);
  v.Field("oracle", spec.oracle);
  v.Section("em", p.em);
  v.Section("grid", p.grid);
  v.Field("esdf_max_distance", p.esdf.max_distance);
}

struct MappingSection {
  MappingSpec* spec;
  planner::mapping::MapBuilderParams* params;
  void Validate() const { params->Validate(); }
};
template <class V>
void VisitFields(V& v, MappingSection& m) {
  VisitMapping(v, *m.spec, *m.params);
}

// "planner": schedule, consensus switch and the solve's parameters. Its Validate() runs all of
// AutopilotParams::Validate() (the planner's, the safety monitor's and the autopilot's own
// checks; the map was checked by "mapping", and "active_sensing" is read after it), so that a
// bad value is named at its line here rather than when the simulation is built.
struct PlannerSection {
  PlanningSpec* spec;
  planner::AutopilotParams* autopilot;
  void Validate() const {
    spec->Validate();
    autopilot->Validate();
    if (!(spec->consensus_wait_s < autopilot->lead_time)) {
      throw std::invalid_argument("consensus_wait_s: must be < lead_time (" +
                                  std::to_string(autopilot->lead_time) + ")");
    }
  }
};
template <class V>
void VisitFields(V& v, PlannerSection& s) {
  PlanningSpec& sp = *s.spec;
  planner::AutopilotParams& a = *s.autopilot;
  planner::formation::FormationPlannerParams& p = a.planner;
  v.Field("rate_hz", sp.rate_hz, Range{0.05, 100});
  v.Field("first_tick_s", sp.first_tick_s, kNonNegative);
  v.Field("state_wait_s", sp.state_wait_s, kNonNegative);
  v.Field("consensus_wait_s", sp.consensus_wait_s, kPositive);
  v.Field("recovery_ticks", sp.recovery_ticks);
  v.Enum("consensus", a.consensus, kConsensusModeNames);
  // Scenario limits: a plan starts at most 10 s after its tick, the stop check looks at most
  // 60 s ahead, messages go out in at most 64 copies, losses are measured over at most 1000
  // ticks; knots of a plan are 0.02 s (the solve's size goes as 1 / dt) to 5 s apart.
  v.Field("lead_time", a.lead_time, AtMost(10.0));
  v.Field("goal_reached_distance", a.goal_reached_distance);
  v.Field("brake_clearance", a.safety.brake_clearance);
  v.Field("brake_acceleration", a.safety.brake_acceleration);
  v.Field("swarm_filter_radius", a.swarm_filter_radius);
  v.Field("blocked_radius", a.blocked_radius);
  v.Field("blocked_lifetime", a.blocked_lifetime);
  v.Field("max_blocked_points", a.max_blocked_points);
  v.Field("stop_clearance", a.safety.stop_clearance);
  v.Field("stop_horizon", a.safety.stop_horizon, AtMost(60.0));
  v.Field("residual_loss", a.residual_loss);
  v.Field("max_message_copies", a.max_message_copies, AtMost(64));
  v.Field("loss_window_ticks", a.loss_window_ticks, AtMost(1000));
  v.Field("planners_per_tick", a.planners_per_tick, AtMost(65535));
  v.Field("start_tolerance", a.start_tolerance);
  v.Field("dt", p.dt, Range{0.02, 5.0});
  v.Field("max_velocity", p.max_velocity);
  v.Field("max_acceleration", p.max_acceleration);
  v.Field("cruise_speed", p.cruise_speed);
  v.Field("safety_distance", p.safety_distance);
  v.Field("reciprocal_distance", p.reciprocal_distance);
  v.Field("min_clearance", p.clearance.min_clearance);
  v.Field("clearance_start_slack", p.clearance.start_slack);
  v.Field("clearance_escape_rate", p.clearance.escape_rate);
  v.Field("clearance_escape_acceleration", p.clearance.escape_acceleration);
  v.Field("min_separation", p.min_separation);
  v.Field("fallback_inflation", p.fallback_inflation);
  v.Field("column_formation_weight", p.column_formation_weight);
  v.Field("slow_retry_factor", p.slow_retry_factor);
  v.Field("perturbation_stddev", p.perturbation_stddev);
  // At most 100 retries and 1e7 cost evaluations a solve.
  v.Field("max_retries", p.max_retries, AtMost(100));
  v.Field("max_evaluations", p.lbfgs.max_evaluations, AtMost(1e7));
  v.Section("weights", p.weights);
  v.Section("front_end", p.front_end);
}

// "active_sensing": yaw policy and DPSO. Its Validate() runs AutopilotParams::Validate() again
// for the yaw planner's and the yaw plan's checks (what "planner" holds passed it already).
struct ActiveSensingSection {
  planner::AutopilotParams* autopilot;
  void Validate() const { autopilot->Validate(); }
};
template <class V>
void VisitFields(V& v, ActiveSensingSection& s) {
  planner::AutopilotParams& a = *s.autopilot;
  v.Enum("policy", a.yaw_policy, kYawPolicyNames);
  planner::active_sensing::DpsoParams& d = a.yaw.dpso;
  // At most 10000 particles, iterations and iterations between broadcasts, 100 yaw points.
  v.Field("particles", d.num_particles, AtMost(10000));
  v.Field("iterations", d.num_iterations, AtMost(10000));
  v.Field("broadcast_every", d.broadcast_every, AtMost(10000));
  v.Field("inertia", d.inertia);
  v.Field("cognitive", d.cognitive);
  v.Field("social", d.social);
  v.Field("warm_start", d.warm_start);
  v.Field("reachable_yaws", a.yaw.reachable_yaws);
  v.Section("weights", a.yaw.weights);
  v.Field("yaw_points", a.yaw_plan_points, AtMost(100));
  v.Field("yaw_spacing", a.yaw_plan_spacing);
  v.Field("max_yaw_rate", a.max_yaw_rate);
  v.Field("look_ahead", a.yaw_look_ahead);
}

template <class V>
void VisitFields(V& v, Scenario& s) {
  v.Field("name", s.name);
  v.Field("seed", s.seed);
  v.Section("world", s.world);
  v.Section("vehicle", s.vehicle);
  v.Section("formation", s.formation);
  v.Field("start", s.start_W, kPosition);
  v.Field("goal", s.goal_W, kPosition);
  v.Section("mission", s.mission);
  v.Section("camera", s.camera);
  v.Section("network", s.network);
  MappingSection mapping{&s.mapping, &s.autopilot.map};
  v.Section("mapping", mapping);
  PlannerSection planner_section{&s.planning, &s.autopilot};
  v.Section("planner", planner_section);
  ActiveSensingSection active{&s.autopilot};
  v.Section("active_sensing", active);
  v.Section("rates", s.rates);
  v.Section("outputs", s.outputs);
}

void PlanningSpec::Validate() const {
  if (!(consensus_wait_s > state_wait_s)) {
    throw std::invalid_argument("consensus_wait_s: must exceed state_wait_s");
  }
  if (!(rate_hz > 0.0) || consensus_wait_s >= 1.0 / rate_hz) {
    throw std::invalid_argument("consensus_wait_s: must be shorter than the tick period");
  }
}

planner::active_sensing::CameraFrustum CameraFrustumOf(const vehicles::DepthCameraParams& camera) {
  planner::active_sensing::CameraFrustum f;
  f.horizontal_fov = DegToRad(camera.fov_deg);
  f.aspect_ratio = static_cast<double>(camera.width_px) / camera.height_px;
  f.max_depth = camera.max_range;
  return f;
}

void ReferenceSpec::Validate() const {
  if (type == ReferenceType::kCircle || type == ReferenceType::kFigureEight) {
    if (!(radius > 0.0)) throw std::invalid_argument("radius: must be > 0");
  }
}

void RatesSpec::Validate() const {
  const double ratio = physics_hz / control_hz;
  if (ratio < 1.0 || std::abs(ratio - std::round(ratio)) > 1e-9) {
    throw std::invalid_argument("control_hz: physics_hz / control_hz must be an integer >= 1 (got " +
                                std::to_string(ratio) + ")");
  }
}

namespace {

constexpr int kMaxFormationUavs = 64;

// The shapes whose slots come from formation.spacing (the others have fixed slots).
bool TakesSpacing(FormationShape shape) {
  return shape == FormationShape::kLine || shape == FormationShape::kGrid ||
         shape == FormationShape::kWedge || shape == FormationShape::kCircle;
}

// The UAV count, rows and columns against the shape, before a formation is built from them.
void CheckFormationCount(const FormationSpec& f, const YamlReader& root) {
  const YAML::Node at = root.At("formation");
  const std::string shape = NameOf(f.shape, kFormationShapeNames);
  const bool grid = f.shape == FormationShape::kGrid;
  if (grid && (f.rows < 1 || f.columns < 1)) {
    root.Fail(at, f.rows < 1 ? "formation.rows" : "formation.columns",
              "required (>= 1) for shape 'grid'");
  }
  if (grid && f.rows * f.columns > kMaxFormationUavs) {
    root.Fail(at, "formation.columns",
              fmt::format("a grid of {} x {} is {} UAVs; at most {}", f.rows, f.columns,
                          f.rows * f.columns, kMaxFormationUavs));
  }
  if (!grid && (f.rows != 0 || f.columns != 0)) {
    root.Fail(at, f.rows != 0 ? "formation.rows" : "formation.columns",
              "applies to shape 'grid' only, not '" + shape + "'");
  }
  if (!TakesSpacing(f.shape) && f.spacing != planner::formation::kDefaultSpacing) {
    root.Fail(at, "formation.spacing",
              "applies to shapes line, grid, wedge and circle; '" + shape + "' has fixed slots "
              "(formation.scale resizes it)");
  }
  if (f.count == 0) return;
  int fixed = 0;  // the only count the shape allows, 0: any in its range
  int least = 2;
  switch (f.shape) {
    case FormationShape::kDiamond: fixed = 4; break;
    case FormationShape::kRectangle:
    case FormationShape::kTriangle: fixed = 6; break;
    case FormationShape::kGrid: fixed = f.rows * f.columns; break;
    case FormationShape::kPoints: fixed = static_cast<int>(f.points.size()); break;
    case FormationShape::kCircle: least = 3; break;
    case FormationShape::kLine:
    case FormationShape::kWedge: break;
  }
  if (fixed > 0 && f.count != fixed) {
    root.Fail(at, "formation.count",
              grid ? fmt::format("{} UAVs, but a grid of {} x {} has {}", f.count, f.rows,
                                 f.columns, fixed)
                   : fmt::format("{} UAVs, but shape '{}' has {}", f.count, shape, fixed));
  }
  if (f.count < least) {
    root.Fail(at, "formation.count", fmt::format("shape '{}' needs at least {} UAVs", shape, least));
  }
}

void CheckScenario(const Scenario& s, const YamlReader& root) {
  if (s.world.generator == WorldGenerator::kFile && s.world.file.empty()) {
    root.Fail(YAML::Node(), "world.file", "required when world.generator is 'file'");
  }
  if (s.formation.points.size() > static_cast<size_t>(kMaxFormationUavs)) {
    root.Fail(root.At("formation"), "formation.points",
              fmt::format("{} points; at most {} UAVs", s.formation.points.size(),
                          kMaxFormationUavs));
  }
  CheckFormationCount(s.formation, root);
  // Two slots closer than two collision radii start their UAVs in contact (or in one place);
  // the slots are numbered as the scenario lists them (a built-in shape: as the run numbers its
  // UAVs).
  if (s.mission.mode == MissionMode::kFormation &&
      (s.formation.shape != FormationShape::kPoints || s.formation.points.size() >= 2)) {
    const bool listed = s.formation.shape == FormationShape::kPoints;
    const char* key = listed ? "formation.points"
                      : TakesSpacing(s.formation.shape) && s.formation.scale == 1.0
                          ? "formation.spacing"
                          : "formation.scale";
    FormationSpec unscaled = s.formation;
    unscaled.scale = 1.0;
    std::vector<Eigen::Vector3d> points = s.formation.points;
    if (!listed) {
      try {
        points = MakeFormation(unscaled).points_ref;
      } catch (const std::invalid_argument& e) {
        root.Fail(root.At("formation"), key, e.what());
      }
    }
    const double contact = 2.0 * s.vehicle.params.collision_radius;
    for (size_t i = 0; i < points.size(); ++i) {
      for (size_t j = i + 1; j < points.size(); ++j) {
        const double d = s.formation.scale * (points[i] - points[j]).norm();
        if (d < contact) {
          root.Fail(root.At("formation"), key,
                    fmt::format("slots {} and {} are {:.3g} m apart (at scale {:g}), closer than "
                                "two collision radii ({:g} m): their UAVs would start in contact",
                                i, j, d, s.formation.scale, contact));
        }
      }
    }
    // And the formation as the run builds it (two slots apart only in height, for one).
    try {
      MakeFormation(s.formation);
    } catch (const std::invalid_argument& e) {
      root.Fail(root.At("formation"), key, e.what());
    }
  }
  // A world file holds no start or goal; say so before anything runs, at the world's line.
  if (s.world.generator == WorldGenerator::kFile && (!s.start_W || !s.goal_W)) {
    root.Fail(root.At("world"), s.start_W ? "goal" : "start",
              "required when world.generator is 'file'");
  }
  if (s.formation.shape == FormationShape::kPoints && s.formation.points.size() < 2) {
    root.Fail(YAML::Node(), "formation.points", "shape 'points' needs at least 2 points");
  }
}

}  // namespace

int FormationSpec::NumAgents() const {
  if (count > 0) return count;
  switch (shape) {
    case FormationShape::kDiamond:
    case FormationShape::kLine: return 4;
    case FormationShape::kRectangle:
    case FormationShape::kTriangle:
    case FormationShape::kCircle: return 6;
    case FormationShape::kWedge: return 5;
    case FormationShape::kGrid: return rows * columns;
    case FormationShape::kPoints: return static_cast<int>(points.size());
  }
  return 0;
}

planner::formation::Formation MakeFormation(const FormationSpec& spec) {
  namespace pf = planner::formation;
  const int n = spec.NumAgents();
  pf::Formation f;
  switch (spec.shape) {
    case FormationShape::kDiamond: f = pf::Diamond(); break;
    case FormationShape::kRectangle: f = pf::Rectangle(); break;
    case FormationShape::kTriangle: f = pf::Triangle(); break;
    case FormationShape::kLine: f = pf::Line(n, spec.spacing); break;
    case FormationShape::kGrid: f = pf::Grid(spec.rows, spec.columns, spec.spacing); break;
    case FormationShape::kWedge: f = pf::Wedge(n, spec.spacing); break;
    case FormationShape::kCircle: f = pf::Circle(n, spec.spacing); break;
    case FormationShape::kPoints: f = pf::FromPoints("points", spec.points); break;
  }
  for (Eigen::Vector3d& p : f.points_ref) p *= spec.scale;
  f.Validate();
  return f;
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& file_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file_name, e.mark.line + 1, "<document>", "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(file_name, 1, "<root>", "expected a map of sections");
  Scenario s;
  s.source_file = file_name;
  YamlReader reader(root, file_name, "");
  VisitFields(reader, s);
  reader.Finish();
  CheckScenario(s, reader);
  return s;
}

Scenario LoadScenario(const std::string& name_or_path) {
  for (const BuiltinScenario& b : BuiltinScenarios()) {
    if (name_or_path == b.name) {
      Scenario s = ParseScenario(b.yaml, std::string("<builtin:") + b.name + ">");
      return s;
    }
  }
  std::ifstream in(name_or_path, std::ios::binary);
  if (!in) {
    throw ScenarioError(name_or_path, 0, "<file>",
                        "no such file and no built-in scenario of that name (see `canopy list`)");
  }
  const std::optional<std::string> text = ReadAtMost(in, kMaxScenarioBytes);
  if (!text) {
    throw ScenarioError(name_or_path, 0, "<file>",
                        "larger than " + std::to_string(kMaxScenarioBytes >> 20) +
                            " MiB: not a scenario");
  }
  Scenario s = ParseScenario(*text, name_or_path);
  s.source_dir = std::filesystem::path(name_or_path).parent_path().string();
  return s;
}

std::string ScenarioToYaml(const Scenario& scenario) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  YamlWriter writer(&out);
  Scenario copy = scenario;
  VisitFields(writer, copy);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

namespace {

// A generator that cannot place what the scenario asks for on this seed (std::runtime_error:
// too many trees for the area, say) is bad input, exit 2, named by the section.
template <class Generate>
world_gen::GeneratedWorld Generated(const Scenario& s, const char* section, Generate&& generate) {
  try {
    return generate();
  } catch (const std::runtime_error& e) {
    throw ScenarioError(s.source_file, 0, section, std::string("cannot be generated: ") + e.what());
  }
}

}  // namespace

world_gen::GeneratedWorld BuildWorld(const Scenario& s) {
  world_gen::GeneratedWorld g;
  const std::uint64_t seed = s.seed;
  switch (s.world.generator) {
    case WorldGenerator::kForest:
      g = Generated(s, "world.forest",
                    [&] { return world_gen::GenerateForest(s.world.forest, seed); });
      break;
    case WorldGenerator::kSharpCorner:
      g = Generated(s, "world.sharp_corner",
                    [&] { return world_gen::GenerateSharpCorner(s.world.sharp_corner, seed); });
      break;
    case WorldGenerator::kNarrowCorridor:
      g = Generated(s, "world.narrow_corridor", [&] {
        return world_gen::GenerateNarrowCorridor(s.world.narrow_corridor, seed);
      });
      break;
    case WorldGenerator::kEmpty:
      g = world_gen::GenerateEmpty(s.world.empty);
      break;
    case WorldGenerator::kFile: {
      std::filesystem::path p(s.world.file);
      if (p.is_relative() && !s.source_dir.empty()) p = std::filesystem::path(s.source_dir) / p;
      try {
        g.world = world_gen::LoadWorld(p.string());
      } catch (const std::runtime_error&) {  // cannot be opened: bad input, like a bad value
        throw ScenarioError(s.source_file, 0, "world.file", "cannot read '" + p.string() + "'");
      }
      g.start_W = Eigen::Vector3d::Zero();
      g.goal_W = Eigen::Vector3d::Zero();
      if (!s.start_W || !s.goal_W) {
        throw ScenarioError(s.source_file, 0, "start/goal", "required with world.generator 'file'");
      }
      break;
    }
  }
  if (s.start_W) g.start_W = *s.start_W;
  if (s.goal_W) g.goal_W = *s.goal_W;
  return g;
}

}  // namespace canopy::experiments
