# The stack configuration read by `quadpips run` (keys documented in config/README.md).
robot: robots/go2.yaml            # robot description (URDF + YAML), relative to this file
world: worlds/go2/flat.yaml       # simulation world (hal: sim)
hal: sim                          # sim | go2 | can | replay
estimator: ground_truth           # ground_truth (sim trials, as the paper) | kalman
executive:
  mode: deterministic             # deterministic (sim, replay) | real_time (robot)
  # duration: 10.0                # s of logical time; absent: until the sim trial is decided
perception: perception.yaml         # egocan settings (absent: no perception chain)
regions: regions.yaml               # superpixels and convex regions
planning: planning.yaml             # torso and foothold search
control: control.yaml               # the MPC's per-robot tunables
walking:                            # the MPC walks the robot to the goal (absent: it stands)
  gaits: gaits.yaml                 # gait file, relative to this file
  gait: trot                        # its gait
  speed: 0.5                        # m/s toward the goal
  regions: true                     # MPC footholds snapped to the perceived planar regions
seed: 1                           # trial seed: sensor noise, start jitter
report_dir: out/run               # where the run's report (trial JSON, timing JSON) goes
