#include "experiments/crash_monitor.h"

#include <gtest/gtest.h>

#include "world_gen/world_description.h"

namespace canopy::experiments {
namespace {

class CrashMonitorTest : public ::testing::Test {
 protected:
  CrashMonitorTest()
      : physics_(world_gen::WorldDescription{}, physics::WorldConfig{}),
        model_(std::make_shared<const vehicles::QuadrotorModel>(
            vehicles::QuadrotorParams::Default980g())) {}
  void AddUav(const Eigen::Vector3d& p_W) {
    SimUav u;
    u.index = static_cast<int>(uavs_.size());
    physics::BodyState s;
    s.p_W = p_W;
    u.vehicle = std::make_unique<vehicles::Quadrotor>(model_, &physics_, s);
    u.airborne = true;
    uavs_.push_back(std::move(u));
  }
  physics::World physics_;
  std::shared_ptr<const vehicles::QuadrotorModel> model_;
  std::vector<SimUav> uavs_;
  EventLog log_;
};

TEST_F(CrashMonitorTest, ObstacleContactCrashesOnce) {
  AddUav({0, 0, 1});
  AddUav({5, 0, 1});
  CrashMonitor m(0.3, 0.0);
  physics::ContactEvent c;
  c.body = 0;
  c.obstacle_id = 17;
  c.impulse = 0.5;
  m.Update(1.0, {c, c}, &uavs_, &log_);
  m.Update(1.001, {c}, &uavs_, &log_);  // the wreck touching the trunk again is no new collision
  ASSERT_EQ(m.collisions().size(), 1u);
  EXPECT_EQ(m.collisions()[0].kind, CollisionKind::kObstacle);
  EXPECT_EQ(m.collisions()[0].obstacle, 17);
  EXPECT_EQ(m.crashed_agents(), std::vector<int>{0});
  EXPECT_TRUE(uavs_[0].crashed);
  EXPECT_FALSE(uavs_[1].crashed);
  EXPECT_DOUBLE_EQ(m.last_crash_time(), 1.0);
  ASSERT_EQ(log_.events().size(), 2u);
  EXPECT_EQ(log_.events()[0].type, EventType::kCollision);
  EXPECT_EQ(log_.events()[1].type, EventType::kCrash);
}

TEST_F(CrashMonitorTest, CentreDistanceBelowTwoRadiiIsAUavCollision) {
  AddUav({0, 0, 1});
  AddUav({0.59, 0, 1});  // two 0.3 m discs overlap below 0.6 m
  AddUav({3, 0, 1});
  CrashMonitor m(0.3, 0.0);
  m.Update(2.0, {}, &uavs_, &log_);
  ASSERT_EQ(m.collisions().size(), 1u);
  EXPECT_EQ(m.collisions()[0].kind, CollisionKind::kUavProximity);
  EXPECT_EQ(m.collisions()[0].uav, 0);
  EXPECT_EQ(m.collisions()[0].other_uav, 1);
  EXPECT_EQ(m.crashed_agents(), (std::vector<int>{0, 1}));
  EXPECT_FALSE(uavs_[2].crashed);
}

TEST_F(CrashMonitorTest, GroundCountsOnlyOnceAirborne) {
  AddUav({0, 0, 0.1});
  uavs_[0].airborne = false;
  CrashMonitor m(0.3, 0.0);
  physics::ContactEvent ground;
  ground.body = 0;
  ground.obstacle_id = world_gen::kGroundId;
  m.Update(0.5, {ground}, &uavs_, &log_);
  EXPECT_TRUE(m.collisions().empty());  // resting on the ground before take-off
  uavs_[0].airborne = true;
  m.Update(0.6, {ground}, &uavs_, &log_);
  ASSERT_EQ(m.collisions().size(), 1u);
  EXPECT_EQ(m.collisions()[0].kind, CollisionKind::kGround);
}

}  // namespace
}  // namespace canopy::experiments
