#include "experiments/crash_monitor.h"

#include <fmt/format.h>

#include "world_gen/world_description.h"

namespace canopy::experiments {
namespace {

// A UAV higher than this above the ground has left it, m.
constexpr double kAirborneHeight = 0.3;

}  // namespace

CrashMonitor::CrashMonitor(double collision_radius, double ground_z)
    : collision_radius_(collision_radius), ground_z_(ground_z) {}

void CrashMonitor::Crash(double t, SimUav* u, const std::string& reason, int other, EventLog* log) {
  if (u->crashed) return;
  u->crashed = true;
  u->vehicle->MarkCrashed();
  crashed_agents_.push_back(u->index);
  last_crash_time_ = t;
  log->Add(t, EventType::kCrash, u->index, other, reason);
}

void CrashMonitor::AddCollision(const Collision& c, const std::string& detail, EventLog* log) {
  collisions_.push_back(c);
  log->Add(c.t, EventType::kCollision, c.uav, c.other_uav, detail);
}

void CrashMonitor::Update(double t, const std::vector<physics::ContactEvent>& contacts,
                          std::vector<SimUav>* uavs_ptr, EventLog* log) {
  std::vector<SimUav>& uavs = *uavs_ptr;
  const int n = static_cast<int>(uavs.size());
  for (const physics::ContactEvent& c : contacts) {
    if (c.body < 0 || c.body >= n) continue;
    SimUav& u = uavs[static_cast<size_t>(c.body)];
    const bool other_flying =
        c.other_body >= 0 && c.other_body < n && !uavs[static_cast<size_t>(c.other_body)].crashed;
    if (c.other_body >= 0) {
      // A contact between two wrecks (or a wreck resting on another) is no new collision.
      if (u.crashed && !other_flying) continue;
      AddCollision({t, c.body, c.other_body, -1, CollisionKind::kUavContact, c.impulse},
                   fmt::format("uav impulse={:.4g}", c.impulse), log);
      Crash(t, &u, "uav contact", c.other_body, log);
      if (c.other_body < n) Crash(t, &uavs[static_cast<size_t>(c.other_body)], "uav contact", c.body, log);
    } else if (c.obstacle_id == world_gen::kGroundId) {
      if (u.airborne && !u.crashed) {
        AddCollision({t, c.body, -1, -1, CollisionKind::kGround, c.impulse},
                     fmt::format("ground impulse={:.4g}", c.impulse), log);
        Crash(t, &u, "ground contact", -1, log);
      }
    } else if (!u.crashed) {
      AddCollision({t, c.body, -1, c.obstacle_id, CollisionKind::kObstacle, c.impulse},
                   fmt::format("obstacle={} impulse={:.4g}", c.obstacle_id, c.impulse), log);
      Crash(t, &u, fmt::format("obstacle {} contact", c.obstacle_id), -1, log);
    }
  }
  // Each state read once: the pairwise check below would otherwise convert every UAV's
  // rotation once per pair.
  states_.clear();
  for (const SimUav& u : uavs) states_.push_back(u.vehicle->state());
  const double min_separation = 2.0 * collision_radius_;
  for (int i = 0; i < n; ++i) {
    SimUav& a = uavs[static_cast<size_t>(i)];
    const physics::BodyState& si = states_[static_cast<size_t>(i)];
    if (!physics::IsFinite(si)) {
      Crash(t, &a, "non-finite state", -1, log);
      continue;
    }
    if (!a.airborne && si.p_W.z() > ground_z_ + kAirborneHeight) a.airborne = true;
    if (a.crashed) continue;
    for (int j = i + 1; j < n; ++j) {
      SimUav& b = uavs[static_cast<size_t>(j)];
      if (b.crashed) continue;
      if ((states_[static_cast<size_t>(j)].p_W - si.p_W).norm() < min_separation) {
        AddCollision({t, i, j, -1, CollisionKind::kUavProximity, 0.0},
                     "centre distance below collision distance", log);
        Crash(t, &a, "uav proximity", j, log);
        Crash(t, &b, "uav proximity", i, log);
      }
    }
  }
}

}  // namespace canopy::experiments
