# Diagnostic (docs/results.md, the 2 x 2 table): the full-system diamond with vehicles that fly
# the adopted B-spline exactly (the paper's simulator), the same collision rule.
name: diag_kinematic
world: {generator: forest}
formation: {shape: diamond}
vehicle: {dynamics: kinematic}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
