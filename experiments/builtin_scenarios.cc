#include "experiments/scenario.h"

namespace canopy::experiments {

const std::vector<BuiltinScenario>& BuiltinScenarios() {
  static const std::vector<BuiltinScenario> kBuiltins = {
      {"hover", "4 UAVs hold a hover for 10 s in the default forest's open start area",
       R"(name: hover
world: {generator: forest}
mission: {mode: reference, num_uavs: 4, spacing: 1.5, time_limit_s: 10, reference: {type: hover}}
)"},
      {"step", "4 UAVs take a 1 m position step along x at t = 1 s (empty world)",
       R"(name: step
world: {generator: empty}
mission: {mode: reference, num_uavs: 4, spacing: 2.0, time_limit_s: 5,
          reference: {type: step, step_size: 1.0, step_time: 1.0}}
)"},
      {"circle", "4 UAVs fly 2 m circles at 2 m/s (empty world)",
       R"(name: circle
world: {generator: empty}
mission: {mode: reference, num_uavs: 4, spacing: 5.0, time_limit_s: 15,
          reference: {type: circle, radius: 2.0, peak_speed: 2.0}}
)"},
      {"figure_eight", "4 UAVs fly a figure-eight at 2 m/s peak with a 0.5 rad/s yaw ramp",
       R"(name: figure_eight
world: {generator: empty}
mission: {mode: reference, num_uavs: 4, spacing: 5.0, time_limit_s: 20,
          reference: {type: figure_eight, radius: 2.5, peak_speed: 2.0, yaw_rate: 0.5}}
)"},
      {"figure_eight_crazyflie", "one Crazyflie 2.x flies a 0.5 m figure-eight at 1 m/s",
       R"(name: figure_eight_crazyflie
world: {generator: empty}
vehicle: {preset: crazyflie2x}
mission: {mode: reference, num_uavs: 1, time_limit_s: 15,
          reference: {type: figure_eight, radius: 0.5, peak_speed: 1.0}}
)"},
  };
  return kBuiltins;
}

}  // namespace canopy::experiments
