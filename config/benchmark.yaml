# The paper's benchmark (Sec. VIII-B), one configuration for every robot, world and method:
# `quadpips eval` (and `quadpips run --robot R --world W --method M --seed S`) start from this
# file. Keys documented in config/README.md; per-robot numbers live in the files it names
# (planning.yaml's robots.<robot>, the robot YAML).
method: quadpips                  # quadpips | smpc | emmpc: the pipeline (sets the walking keys)
robot: robots/anymal_c.yaml       # the paper's benchmark robot (--robot go2 for the Go2)
world: worlds/anymal_c/flat.yaml  # --world <name> picks worlds/<robot>/<name>.yaml
hal: sim
estimator: ground_truth           # ground-truth odometry, as the paper's trials (kalman: the second figure)
executive:
  mode: deterministic
perception: perception.yaml       # egocan + the steppability network (QuadPiPS, S-MPC)
regions: regions.yaml             # superpixels + convex regions; the elevation map (EM-MPC)
planning: planning.yaml           # torso and foothold search (QuadPiPS)
control: control.yaml             # the MPC's per-robot tunables
walking:
  gaits: gaits.yaml
  gait: trot                      # the baselines' gait (QuadPiPS's comes from its plan)
  speed: 0.5                      # m/s, the baselines' twist toward the goal
seed: 1
report_dir: out/benchmark
