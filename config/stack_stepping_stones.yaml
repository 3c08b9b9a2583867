# The planner's own walk (keys documented in config/README.md): the Go2 crosses the ramped
# stepping stones from perception (egocan -> superpixels -> convex regions, the steppability
# network in the loop) on the foothold planner's stances, each stance transition optimised by the
# swing TO (Ipopt) and tracked by the MPC and the WBC. It is the benchmark's QuadPiPS trial of this
# world (config/benchmark.yaml with --robot go2 --world ramped_stepping_stones), with the robot's
# one planner file.
method: quadpips                  # perceived regions, reference swing_to, 5 transitions, continuous
robot: robots/go2.yaml
world: worlds/go2/ramped_stepping_stones.yaml
hal: sim
estimator: ground_truth
executive:
  mode: deterministic
perception: perception.yaml
regions: regions.yaml
planning: planning.yaml
control: control.yaml
walking:
  gaits: gaits.yaml
seed: 1
report_dir: out/stepping_stones
