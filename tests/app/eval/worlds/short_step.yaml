# A short world for the benchmark's own test (tests/app/eval): a 3 cm step 0.5 m ahead, goal 0.9 m.
name: short_step
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 0.9, y: 0.0, radius: 0.25}
time_limit: 3.0
ground: {z: 0.0, role: terrain}
trial: {start_xy: 0.03, start_yaw: 0.05}
features: [{name: step, progress: 0.55}]
geoms:
  - {shape: box, size: [2.0, 2.0, 0.03], pos: [1.5, 0.0, 0.015], name: step}
