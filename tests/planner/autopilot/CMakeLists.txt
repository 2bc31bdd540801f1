canopy_add_test(autopilot_test SOURCES autopilot_test.cc DEPS canopy::planner)
