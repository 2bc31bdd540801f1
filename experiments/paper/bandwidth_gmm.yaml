# Map bandwidth with GMMs (the paper's 5 kbps), the same cloud density as bandwidth_raw:
# 0.05 m voxels (see there). Otherwise the full system, as table1_gmm_stgo.
name: bandwidth_gmm
world: {generator: forest}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 60}
mapping: {share: gmm, voxel_size: 0.05}
active_sensing: {policy: dpso}
outputs: {topdown: false}
