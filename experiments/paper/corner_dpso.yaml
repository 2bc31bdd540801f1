# Sharp corner (Fig. 3): poles hidden behind the corner, DPSO active sensing.
name: corner_dpso
world: {generator: sharp_corner}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 45}
active_sensing: {policy: dpso}
outputs: {topdown: false}
