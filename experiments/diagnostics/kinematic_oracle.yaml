# Diagnostic (docs/results.md, the 2 x 2 table): kinematic vehicles planning on the true world.
name: diag_kinematic_oracle
world: {generator: forest}
formation: {shape: diamond}
vehicle: {dynamics: kinematic}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
mapping: {oracle: true}
outputs: {topdown: false}
