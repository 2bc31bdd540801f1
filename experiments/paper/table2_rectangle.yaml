# Table II: the rectangle formation across the default forest (full system).
name: table2_rectangle
world: {generator: forest}
formation: {shape: rectangle}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
