#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "experiments/enum_names.h"
#include "planner/autopilot.h"
#include "planner/formation/formation.h"
#include "vehicles/depth_camera.h"
#include "vehicles/network.h"
#include "vehicles/quadrotor_model.h"
#include "world_gen/generators.h"

namespace canopy::experiments {

/// The world generator of a scenario.
enum class WorldGenerator { kForest, kSharpCorner, kNarrowCorridor, kEmpty, kFile };
inline constexpr std::array<EnumName<WorldGenerator>, 5> kWorldGeneratorNames = {{
    {"forest", WorldGenerator::kForest},
    {"sharp_corner", WorldGenerator::kSharpCorner},
    {"narrow_corridor", WorldGenerator::kNarrowCorridor},
    {"empty", WorldGenerator::kEmpty},
    {"file", WorldGenerator::kFile},
}};

/// Which world a scenario flies in.
struct WorldSpec {
  WorldGenerator generator = WorldGenerator::kForest;  ///< See kWorldGeneratorNames.
  std::string file;  ///< World JSON, for generator "file" (relative to the scenario).
  world_gen::ForestParams forest;
  world_gen::SharpCornerParams sharp_corner;
  world_gen::NarrowCorridorParams narrow_corridor;
  world_gen::EmptyParams empty;
};

/// Airframe presets.
enum class VehiclePreset { kDefault980g, kCrazyflie2x };
inline constexpr std::array<EnumName<VehiclePreset>, 2> kVehiclePresetNames = {{
    {"default_980g", VehiclePreset::kDefault980g},
    {"crazyflie2x", VehiclePreset::kCrazyflie2x},
}};

/// How a vehicle moves.
enum class VehicleDynamics {
  kRigidBody,  ///< Rotor forces with motor lag on a Bullet rigid body, SE(3) controller.
  kKinematic,  ///< Exactly on its reference (position, velocity, attitude by differential
               ///< flatness), as ego-planner-swarm's fake drone and the paper's simulator;
               ///< collisions as for a rigid body, and a crashed one falls.
};
inline constexpr std::array<EnumName<VehicleDynamics>, 2> kVehicleDynamicsNames = {{
    {"rigid_body", VehicleDynamics::kRigidBody},
    {"kinematic", VehicleDynamics::kKinematic},
}};

/// Airframe: a preset, then any field overridden.
struct VehicleSpec {
  VehiclePreset preset = VehiclePreset::kDefault980g;  ///< See kVehiclePresetNames.
  VehicleDynamics dynamics = VehicleDynamics::kRigidBody;  ///< See VehicleDynamics.
  vehicles::QuadrotorParams params = vehicles::QuadrotorParams::Default980g();
};

/// Shapes of the reference missions.
enum class ReferenceType { kHover, kStep, kCircle, kFigureEight };
inline constexpr std::array<EnumName<ReferenceType>, 4> kReferenceTypeNames = {{
    {"hover", ReferenceType::kHover},
    {"step", ReferenceType::kStep},
    {"circle", ReferenceType::kCircle},
    {"figure_eight", ReferenceType::kFigureEight},
}};

/// Reference trajectory for "reference" missions (no planner): every UAV flies the same shape
/// offset by its start position.
struct ReferenceSpec {
  ReferenceType type = ReferenceType::kHover;  ///< See kReferenceTypeNames.
  double step_size = 1.0;      ///< Position step along W x, m (step).
  double step_time = 1.0;      ///< Time of the step, s (step).
  double radius = 2.0;         ///< Circle radius or figure-eight half-width, m, > 0.
  double peak_speed = 2.0;     ///< Peak speed of circle / figure-eight, m/s, > 0.
  double yaw_rate = 0.0;       ///< Constant yaw rate of the reference, rad/s (a yaw ramp).
  void Validate() const;
};

/// Built-in formation shapes, or explicit points.
enum class FormationShape {
  kDiamond, kLine, kRectangle, kTriangle, kGrid, kWedge, kCircle, kPoints
};
inline constexpr std::array<EnumName<FormationShape>, 8> kFormationShapeNames = {{
    {"diamond", FormationShape::kDiamond},
    {"line", FormationShape::kLine},
    {"rectangle", FormationShape::kRectangle},
    {"triangle", FormationShape::kTriangle},
    {"grid", FormationShape::kGrid},
    {"wedge", FormationShape::kWedge},
    {"circle", FormationShape::kCircle},
    {"points", FormationShape::kPoints},
}};

/// Reference formation. diamond (4 UAVs), rectangle and triangle (6) are the paper's; line,
/// wedge and circle take a UAV count, grid rows and columns, all four a spacing.
struct FormationSpec {
  FormationShape shape = FormationShape::kDiamond;  ///< See kFormationShapeNames.
  std::vector<Eigen::Vector3d> points;  ///< Reference positions for shape "points", m.
  int count = 0;    ///< UAVs; 0: the shape's own (line 4, wedge 5, circle 6, grid rows x columns,
                    ///< points as listed). Checked against the shape.
  int rows = 0;     ///< Shape grid: rows across the direction of travel, required.
  int columns = 0;  ///< Shape grid: UAVs per row, required.
  double spacing = planner::formation::kDefaultSpacing;  ///< Neighbour distance of line, grid,
                                                         ///< wedge and circle, m.
  double scale = 1.0;                   ///< Multiplies the reference formation, > 0.
  /// The UAV count the spec gives (its shape's own when count is 0).
  int NumAgents() const;
};

/// What the UAVs do: fly the paper's system to a goal, or track analytic references.
enum class MissionMode { kFormation, kReference };
inline constexpr std::array<EnumName<MissionMode>, 2> kMissionModeNames = {{
    {"formation", MissionMode::kFormation},
    {"reference", MissionMode::kReference},
}};

/// What the UAVs do.
struct MissionSpec {
  MissionMode mode = MissionMode::kFormation;  ///< See kMissionModeNames.
  int num_uavs = 4;                ///< UAVs of a reference mission (formation: from the shape).
  double spacing = 2.0;            ///< Start spacing of a reference mission along y, m.
  ReferenceSpec reference;
  bool takeoff = false;            ///< Start landed on the ground instead of hovering.
  double goal_radius = 2.5;        ///< A UAV has arrived within this distance of the goal, m
                                   ///< (in a formation, at least its slot's reach from the
                                   ///< centre, formation::SlotReaches, plus
                                   ///< planner.goal_reached_distance).
  double time_limit_s = 60.0;      ///< Trial ends (failed unless all arrived), s, > 0.
};

/// Loop rates.
struct RatesSpec {
  double physics_hz = 1000.0;   ///< Physics step rate, Hz (the physics step is 1 / this).
  double control_hz = 500.0;    ///< Attitude controller rate, Hz; physics_hz / control_hz integer.
  double record_hz = 50.0;      ///< trajectory.csv rows per UAV per second, Hz.
  void Validate() const;
};

/// Camera layout of a video.
enum class VideoView { kChase, kTop, kFixed, kSideBySide };
inline constexpr std::array<EnumName<VideoView>, 4> kVideoViewNames = {{
    {"chase", VideoView::kChase},
    {"top", VideoView::kTop},
    {"fixed", VideoView::kFixed},
    {"side_by_side", VideoView::kSideBySide},
}};

/// What a run writes besides metrics and logs.
struct OutputsSpec {
  bool video = false;          ///< Render video.mp4 live (needs EGL).
  double video_fps = 30.0;     ///< Frames per sim second.
  int video_width = 960;       ///< px.
  int video_height = 540;      ///< px.
  VideoView view = VideoView::kChase;  ///< See kVideoViewNames (fixed is for canopy render).
  bool topdown = true;         ///< topdown.png figure at the end.
  bool dump_map = false;       ///< Map dump (occupancy points + ESDF slice PNG) at the end.
  bool plans = false;          ///< plans.jsonl: every UAV's solve at every tick (status, figures,
                               ///< centre path, agent paths, control points) and the occupied
                               ///< cells of its map near the flight height.
};


/// Formation planning schedule (the parameters of the solve and the consensus mode live in
/// AutopilotParams).
struct PlanningSpec {
  double rate_hz = 1.0;             ///< Synchronous planning ticks per second, Hz, > 0 (1 Hz: a
                                    ///< plan is flown long enough to commit to a gap).
  double first_tick_s = 0.2;        ///< Time of the first tick (after the first frames), s.
  double state_wait_s = 0.02;       ///< After a tick: start states exchanged, then solve, s.
  double consensus_wait_s = 0.24;   ///< After a tick: the candidates' deadline (adopt), s;
                                    ///< > state_wait_s and < lead_time. As late as the plan
                                    ///< start allows: the consensus holds under one-way
                                    ///< latencies up to consensus_wait_s - state_wait_s.
  bool recovery_ticks = true;       ///< After an emergency stop the swarm replans at the next
                                    ///< free slot of the tick period (a slot: the shortest
                                    ///< whole fraction of the period longer than
                                    ///< consensus_wait_s) instead of at the next regular tick.
  void Validate() const;
};

/// Map sharing switches (the mapping parameters live in AutopilotParams::map).
struct MappingSpec {
  double share_rate_hz = 5.0;   ///< Frames fitted, inserted and shared per second per UAV, Hz;
                                ///< the camera rate caps it.
  bool oracle = false;          ///< Diagnostic: every UAV's grid and ESDF are the true world
                                ///< (the cameras, fits and sharing still run and are counted,
                                ///< but insert nothing): separates perception from planning.
};

/// A complete, validated scenario. Same scenario and seed => bit-identical logs.
struct Scenario {
  std::string name = "unnamed";
  std::uint64_t seed = 1;
  WorldSpec world;
  VehicleSpec vehicle;
  FormationSpec formation;
  std::optional<Eigen::Vector3d> start_W;  ///< Formation centre start; default the generator's.
  std::optional<Eigen::Vector3d> goal_W;   ///< Formation centre goal; default the generator's.
  MissionSpec mission;
  vehicles::DepthCameraParams camera;
  vehicles::NetworkParams network;
  planner::AutopilotParams autopilot;  ///< Onboard stack (its defaults are the ones flown).
  PlanningSpec planning;
  MappingSpec mapping;
  RatesSpec rates;
  OutputsSpec outputs;
  std::string source_file = "<builtin>";  ///< Where it was read from (not written out).
  std::string source_dir;                 ///< Directory for relative paths (not written out).
};

/// The frustum of a scenario's depth camera, as the yaw planner and the renderer see it.
planner::active_sensing::CameraFrustum CameraFrustumOf(const vehicles::DepthCameraParams& camera);

/// The reference formation of a scenario (a built-in shape or its points, times its scale).
/// Throws std::invalid_argument for points the formation planner cannot use.
planner::formation::Formation MakeFormation(const FormationSpec& spec);

/// Largest scenario file LoadScenario reads, bytes (scenarios are a few kilobytes).
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{1} << 20;

/// Parses a scenario. Throws ScenarioError ("file:line: key: what is wrong") on any bad input.
Scenario ParseScenario(const std::string& yaml_text, const std::string& file_name);
/// Loads a scenario file, or a built-in scenario when `name_or_path` names one.
Scenario LoadScenario(const std::string& name_or_path);
/// The resolved scenario with every default spelled out, as YAML.
std::string ScenarioToYaml(const Scenario& scenario);

/// Built-in scenarios: name, one-line description, YAML text.
struct BuiltinScenario {
  const char* name;
  const char* description;
  const char* yaml;
};
const std::vector<BuiltinScenario>& BuiltinScenarios();

/// The generated (or loaded) world of a scenario, with start and goal resolved.
world_gen::GeneratedWorld BuildWorld(const Scenario& scenario);

}  // namespace canopy::experiments
