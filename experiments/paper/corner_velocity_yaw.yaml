# Sharp corner (Fig. 3): the velocity-direction-consistency yaw baseline.
name: corner_velocity_yaw
world: {generator: sharp_corner}
formation: {shape: diamond}
mission: {mode: formation, time_limit_s: 45}
active_sensing: {policy: velocity}
# A 2 m/s^2 emergency brake, as the built-in pair (docs/results.md, the brake sweep).
planner: {brake_acceleration: 2}
outputs: {topdown: false}
