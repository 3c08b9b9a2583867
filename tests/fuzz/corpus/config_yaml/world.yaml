name: fuzz
start: {x: 0.0, y: 0.0, yaw: 0.1}
goal: {x: 2.0, y: 0.0, radius: 0.25}
time_limit: 10.0
ground: {z: -1.0, role: hazard}
trial: {start_xy: 0.03, start_yaw: 0.05}
geoms:
  - {shape: box, size: [2.5, 3.0, 1.0], pos: [-0.25, 0.0, -0.5], name: start}
  - {shape: capsule, radius: 0.05, length: 0.6, pos: [1.5, 0.0, 0.05], rpy: [0.0, 1.57, 2.07], role: obstacle}
  - {shape: cylinder, radius: 0.1, length: 0.3, pos: [1.0, 0.5, 0.1]}
