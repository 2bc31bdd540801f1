# Table I, "STGO": consensus on the lowest cost, but no map sharing.
name: table1_stgo
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: none}
active_sensing: {policy: dpso}
outputs: {topdown: false}
