# Sharp corner (Fig. 3): poles hidden behind the corner, DPSO active sensing.
name: corner_dpso
world: {generator: sharp_corner}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 45}
active_sensing: {policy: dpso}
# A 2 m/s^2 emergency brake, as the built-in pair (docs/results.md, the brake sweep).
planner: {brake_acceleration: 2}
outputs: {topdown: false}
