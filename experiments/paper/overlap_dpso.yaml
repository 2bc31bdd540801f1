# FOV overlap on the line formation (Fig. 4b): DPSO yaw.
name: overlap_dpso
world: {generator: forest}
formation: {shape: line}
mission: {mode: formation, time_limit_s: 60}
active_sensing: {policy: dpso}
outputs: {topdown: false}
