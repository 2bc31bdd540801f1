# Map bandwidth baseline: raw downsampled clouds instead of GMMs (the paper's 200 kbps).
# Both bandwidth cells downsample at 0.05 m (about 2,100 points per frame), the cloud density
# the paper's figures imply (200 kbps of 12-byte points is about 2,100 points per second; its
# 5 kbps of GMMs about one message per second); the other cells fly the default 0.1 m.
name: bandwidth_raw
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: raw, voxel_size: 0.05}
active_sensing: {policy: dpso}
outputs: {topdown: false}
