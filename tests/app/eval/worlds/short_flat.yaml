# A short world for the benchmark's own test (tests/app/eval): flat ground, the goal 0.6 m ahead.
name: short_flat
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 0.6, y: 0.0, radius: 0.25}
time_limit: 3.0
ground: {z: 0.0, role: terrain}
trial: {start_xy: 0.03, start_yaw: 0.05}
features: [{name: halfway, progress: 0.5}]
geoms: []
