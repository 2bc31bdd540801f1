# Table I, "GMM": maps shared, but every UAV flies its own result (no STGO).
name: table1_gmm
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
planner: {consensus: own}
active_sensing: {policy: dpso}
outputs: {topdown: false}
