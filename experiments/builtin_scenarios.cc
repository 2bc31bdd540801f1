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
      {"forest_diamond",
       "the main job: 4 UAVs in a diamond cross the default forest (GMM + STGO + DPSO yaw)",
       R"(name: forest_diamond
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"sparse_forest_diamond", "forest_diamond in a 60-tree forest (same area)",
       R"(name: sparse_forest_diamond
world: {generator: forest, forest: {num_trees: 60}}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"forest_diamond_velocity_yaw", "forest_diamond with the velocity-direction yaw baseline",
       R"(name: forest_diamond_velocity_yaw
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: velocity}
)"},
      {"forest_diamond_gmm_only", "Table I ablation 'GMM': every UAV flies its own result",
       R"(name: forest_diamond_gmm_only
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
planner: {consensus: own}
active_sensing: {policy: dpso}
)"},
      {"forest_diamond_stgo_only", "Table I ablation 'STGO': no map sharing",
       R"(name: forest_diamond_stgo_only
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: none}
active_sensing: {policy: dpso}
)"},
      {"forest_diamond_raw", "bandwidth baseline: raw downsampled clouds shared instead of GMMs",
       R"(name: forest_diamond_raw
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: raw}
active_sensing: {policy: dpso}
)"},
      {"forest_line", "Table II: 4 UAVs in a line cross the default forest",
       R"(name: forest_line
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"forest_rectangle", "Table II: 6 UAVs in a 2 x 3 rectangle cross the default forest",
       R"(name: forest_rectangle
world: {generator: forest}
formation: {shape: rectangle}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"forest_triangle", "Table II: 6 UAVs in a 1-2-3 triangle cross the default forest",
       R"(name: forest_triangle
world: {generator: forest}
formation: {shape: triangle}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"forest_grid16",
       "16 UAVs in a 4 x 4 grid cross a 60-tree forest",
       R"(name: forest_grid16
world: {generator: forest, forest: {num_trees: 60}}
formation: {shape: grid, rows: 4, columns: 4}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"forest_line8", "8 UAVs abreast cross a 60-tree forest",
       R"(name: forest_line8
world: {generator: forest, forest: {num_trees: 60, keep_out_radius: 5, margin: 8}}
formation: {shape: line, count: 8}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"corner_dpso",
       "sharp corner with poles hidden behind it, DPSO active sensing, a 2 m/s^2 emergency brake",
       R"(name: corner_dpso
# The emergency brake at 2 m/s^2, below the plans' 3 m/s^2 (the default 6 m/s^2 stops a swarm
# that sees the poles late, whatever its yaw): the paper's simulator has no manoeuvre beyond
# its plans, so the yaw policy decides the corner (docs/results.md, the brake sweep).
world: {generator: sharp_corner}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 45}
active_sensing: {policy: dpso}
planner: {brake_acceleration: 2}
)"},
      {"corner_velocity_yaw",
       "sharp corner with poles hidden behind it, velocity-direction yaw, a 2 m/s^2 emergency "
       "brake",
       R"(name: corner_velocity_yaw
# corner_dpso with the baseline's yaw; the same 2 m/s^2 brake, for the reason given there.
world: {generator: sharp_corner}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 45}
active_sensing: {policy: velocity}
planner: {brake_acceleration: 2}
)"},
      {"line_overlap_dpso", "line formation in the forest: FOV overlap with DPSO yaw",
       R"(name: line_overlap_dpso
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
)"},
      {"line_overlap_velocity_yaw", "line formation in the forest: FOV overlap with velocity yaw",
       R"(name: line_overlap_velocity_yaw
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: velocity}
)"},
  };
  return kBuiltins;
}

}  // namespace canopy::experiments
