# Diagnostic (docs/results.md, the 2 x 2 table): the full-system diamond planning on the true
# world instead of the cameras' maps (the cameras, fits and sharing still run).
name: diag_oracle
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
mapping: {oracle: true}
outputs: {topdown: false}
