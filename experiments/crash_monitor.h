#pragma once

#include <optional>
#include <vector>

#include "experiments/event_log.h"
#include "experiments/sim_uav.h"
#include "physics/world.h"

namespace canopy::experiments {

/// What a UAV collided with.
enum class CollisionKind {
  kUavContact,    ///< A Bullet contact with another UAV.
  kUavProximity,  ///< Centre distance below two collision radii (PAPER.md sec. 4).
  kGround,        ///< The ground, after leaving it.
  kObstacle,      ///< A tree, wall or pole.
};

/// One collision, as the crash monitor saw it.
struct Collision {
  double t = 0.0;       ///< s.
  int uav = -1;
  int other_uav = -1;   ///< The other UAV (UAV collisions), else -1.
  int obstacle = -1;    ///< world_gen obstacle id (obstacle collisions), else -1.
  CollisionKind kind = CollisionKind::kObstacle;
  double impulse = 0.0;  ///< N s (contacts only).
};

/// What a UAV was doing when it collided (filled in by the Simulation from the mission and the
/// true world).
struct CollisionContext {
  bool braking = false;  ///< Its autopilot was braking (an emergency stop, or no safe plan).
  std::optional<double> planned_clearance_m;  ///< Its own map's distance at its reference position
                                              ///< less the collision radius: what its planner
                                              ///< believed the clearance was, m.
  double reference_clearance_m = 0.0;  ///< True clearance of its reference position: distance to
                                       ///< the obstacle surfaces less the collision radius, m.
  double true_clearance_m = 0.0;       ///< The same for the vehicle itself, m.
  double tracking_error_m = 0.0;       ///< |p - p_ref|, m.
};

/// The trial's collision rule: every Bullet contact of a flying UAV with an obstacle, another UAV
/// or (once airborne) the ground, and every centre distance below two collision radii, is a
/// collision; the UAVs involved crash (fall under physics and stay crashed). A non-finite state
/// ends a flight as a crash too.
class CrashMonitor {
 public:
  CrashMonitor(double collision_radius, double ground_z);

  /// Applies one physics step (its contacts, the UAVs' states at time t): marks `uavs` crashed
  /// and airborne, and logs `collision` and `crash` events.
  void Update(double t, const std::vector<physics::ContactEvent>& contacts,
              std::vector<SimUav>* uavs, EventLog* log);

  const std::vector<Collision>& collisions() const { return collisions_; }
  /// UAVs in the order they crashed.
  const std::vector<int>& crashed_agents() const { return crashed_agents_; }
  double last_crash_time() const { return last_crash_time_; }

 private:
  void Crash(double t, SimUav* uav, const std::string& reason, int other, EventLog* log);
  void AddCollision(const Collision& c, const std::string& detail, EventLog* log);

  double collision_radius_;
  double ground_z_;
  std::vector<Collision> collisions_;
  std::vector<int> crashed_agents_;
  double last_crash_time_ = 0.0;
  std::vector<physics::BodyState> states_;  ///< Update's scratch: the UAVs' states this step.
};

}  // namespace canopy::experiments
