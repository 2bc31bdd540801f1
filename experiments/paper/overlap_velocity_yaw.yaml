# FOV overlap on the line formation (Fig. 4a): velocity-direction yaw. Its DPSO counterpart
# (Fig. 4b) is table2_line, the same line formation with the full system.
name: overlap_velocity_yaw
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: velocity}
outputs: {topdown: false}
