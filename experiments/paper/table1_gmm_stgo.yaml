# Table I, "GMM+STGO": the full system (GMM map sharing, STGO consensus, DPSO yaw).
name: table1_gmm_stgo
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
