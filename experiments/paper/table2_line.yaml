# Table II: the line formation across the default forest (full system).
name: table2_line
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
