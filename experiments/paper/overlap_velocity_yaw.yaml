# FOV overlap on the line formation (Fig. 4a): velocity-direction yaw.
name: overlap_velocity_yaw
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: velocity}
outputs: {topdown: false}
