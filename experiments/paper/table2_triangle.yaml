# Table II: the triangle formation across the default forest (full system).
name: table2_triangle
world: {generator: forest}
formation: {shape: triangle}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
