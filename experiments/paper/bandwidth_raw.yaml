# Map bandwidth baseline: raw downsampled clouds instead of GMMs (the paper's 200 kbps).
name: bandwidth_raw
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: raw}
active_sensing: {policy: dpso}
outputs: {topdown: false}
