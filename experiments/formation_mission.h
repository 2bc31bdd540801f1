#pragma once

#include <memory>
#include <vector>

#include "common/random.h"
#include "experiments/event_log.h"
#include "experiments/mission.h"
#include "experiments/scenario.h"
#include "experiments/sim_uav.h"
#include "experiments/swarm_comms.h"
#include "physics/world.h"
#include "planner/active_sensing/perception.h"
#include "planner/active_sensing/yaw_plan.h"
#include "planner/autopilot.h"
#include "planner/formation/formation.h"
#include "vehicles/depth_camera.h"

namespace canopy::experiments {

/// Physics steps between the parts of a formation mission's schedule.
struct FormationSchedule {
  int camera_every = 1;             ///< Frames captured, fitted and shared.
  int tick_every = 1;               ///< Synchronous planning ticks.
  std::int64_t first_tick_step = 0; ///< Step of tick 0.
  int state_offset = 0;             ///< Steps after a tick: solve (start states exchanged).
  int adopt_offset = 0;             ///< Steps after a tick: adopt the lowest cost.
  /// Slots per regular tick period: a recovery tick (Autopilot::WantsRecoveryTick) may begin at
  /// the start of slots 1 .. slots - 1 and ends (adopts) before the next slot. Tick ids count
  /// slots (regular tick k is slots * k), so that they increase with time and every UAV derives
  /// the same id from the clock. 1: no recovery ticks.
  int slots = 1;
  int slot_every = 1;               ///< Steps per slot.
};
FormationSchedule MakeFormationSchedule(const Scenario& scenario);

/// The paper's system on every UAV: depth frames -> GMM -> map sharing, synchronous planning
/// ticks (start states, every UAV's solve for all, STGO adoption), and the yaw plan (DPSO or the
/// velocity baseline).
class FormationMission : public Mission {
 public:
  /// `uavs`, `physics` and `log` belong to the Simulation and outlive the mission.
  FormationMission(const Scenario& scenario, const world_gen::GeneratedWorld& world,
                   const std::vector<Eigen::Vector3d>& starts, double start_yaw,
                   const physics::World* physics, std::vector<SimUav>* uavs, EventLog* log);

  void BeforeControl(std::int64_t step, double t) override;
  vehicles::FlatOutput Reference(int uav, double t) override;
  bool has_goal() const override { return true; }
  const planner::formation::Formation* formation() const override { return &formation_; }
  const planner::Autopilot* autopilot(int uav) const override;
  std::vector<Eigen::Vector3d> PlannedPath(int uav, double t) const override;
  bool Braking(int uav) const override;
  std::optional<double> MapClearance(int uav, const Eigen::Vector3d& p_W) const override;
  MissionFigures Figures(double duration_s) const override;
  const std::string& plans_jsonl() const override { return plans_jsonl_; }

 private:
  void Perception(double t);
  void PlanningStep(std::int64_t step, double t);
  /// Begins tick `tick` at `step` for the UAVs in `participants`.
  void StartTick(std::int64_t step, double t, std::uint32_t tick, std::vector<int> participants);
  void PlanYaws(std::uint32_t tick);
  /// Adds the plan's overlap rate at each decision time to the planned-overlap mean.
  void AddPlannedOverlap(const planner::active_sensing::YawPlanRequest& request,
                         const planner::active_sensing::YawPlan& plan);
  void LogPlan(double t, int uav);
  /// Broadcasts a consensus message (none when empty) in the sender's message_copies(), or
  /// stop_copies() for a stop.
  void BroadcastConsensus(int uav, double t, const std::vector<std::uint8_t>& bytes,
                          bool is_stop);

  const Scenario& scenario_;
  const physics::World* physics_;
  std::vector<SimUav>* uavs_;
  EventLog* log_;
  FormationSchedule schedule_;
  planner::formation::Formation formation_;
  vehicles::DepthCamera camera_;
  double world_start_z_;
  std::unique_ptr<planner::active_sensing::FrustumCellTable> frustum_table_;
  std::vector<std::unique_ptr<planner::Autopilot>> autopilots_;
  std::vector<Rng> camera_rngs_;
  /// The frame being processed, kept so that its buffers are not allocated per frame.
  vehicles::DepthFrame frame_;
  std::unique_ptr<SwarmComms> comms_;
  std::uint32_t tick_ = 0;
  std::int64_t tick_step_ = 0;      ///< Step at which tick_ began.
  std::vector<int> participants_;   ///< The UAVs that take part in tick_.
  std::string plans_jsonl_;
  TimingStats gmm_fit_, occupancy_insert_, esdf_update_, formation_plan_, dpso_;
  double planned_overlap_sum_ = 0.0;  ///< Over the yaw plans' decision times.
  int planned_overlap_count_ = 0;
};

}  // namespace canopy::experiments
