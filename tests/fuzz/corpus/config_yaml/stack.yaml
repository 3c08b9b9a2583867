robot: robots/go2.yaml
world: worlds/go2/flat.yaml
hal: sim
estimator: kalman
executive: {mode: deterministic, duration: 2.0}
planning: planning.yaml
control: control.yaml
walking: {gaits: gaits.yaml, gait: trot, speed: 0.4, regions: false}
faults: [{kind: nan_joint, at: 0.5, duration: 0.01, joint: 3}]
seed: 7
