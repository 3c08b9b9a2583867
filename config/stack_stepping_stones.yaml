# The planner's own walk (keys documented in config/README.md): the Go2 crosses the ramped
# stepping stones on the foothold planner's stances, each stance transition optimised by the
# swing TO (Ipopt) and tracked by the MPC and the WBC. The planners take the world's exact
# geometry as their planar regions (region_source: world), as the trials take the ground-truth
# state: this run checks planning and control, not perception.
robot: robots/go2.yaml
world: worlds/go2/ramped_stepping_stones.yaml
hal: sim
estimator: ground_truth
executive:
  mode: deterministic
region_source: world              # perception (egocan -> regions) | world (sim: exact geometry)
planning: planning_stepping_stones.yaml  # planning.yaml with four deviations for the stones (its header)
walking:
  gaits: gaits.yaml
  reference: swing_to             # twist (operator twist, MPC footholds) | swing_to (the planner's)
  transitions: 5                  # stance transitions per swing-TO reference (1..5)
  continuous: true                # the plan's next stances continue the reference: no stops
  regions: true                   # the MPC's touchdowns constrained to the planned regions
camera_rate_hz: -1                # no camera: nothing perceives in this run
seed: 1
report_dir: out/stepping_stones
