# Foothold planning for the swing-TO walk over stepping stones (config/stack_stepping_stones.yaml):
# planning.yaml (the authors' Go2 configuration) with four deviations, each marked "(stones)".
# Every key is documented in README-planning.md. With planning.yaml itself the Go2 stops on the
# landing of the ramped stepping stones: on their 0.22 m pitch no next stance is within lift-off
# reach (the torso sits midway between rows two apart, so a front foot would need 0.44 m of the
# 0.425 m reach), the 0.25 m node spacing merges the stones' torso nodes into a graph with gaps,
# the standing trot sags during the diagonal swings and slipped a stance foot on the ramp, and a
# 0.25 m local goal tolerance stops the walk 0.29 m from the goal (the trial's radius: 0.25 m).

torso_search:
  yaw_step: 0.392699081698724   # rad, Delta gamma_torso = pi/8: 16 yaw nodes per region over -pi..pi
  max_yaw_difference: 0.392699081698724  # rad, Delta gamma^max_torso on an edge (ours: one yaw step)
  yaw_weight: 1.0               # m per rad: edge weight = distance + yaw_weight * |yaw difference|
  max_expansions: 20000         # A* expansions per plan (a 300-region graph has 4800 nodes)
  max_time_ms: 1.5              # wall-clock budget per plan; 0 = none (deterministic replay)

foothold_search:
  gait: static_walk             # (stones) one foot at a time; planning.yaml: standing_trot
  reach_frame: touchdown        # (stones) reach from the new stance's torso; planning.yaml: liftoff (the paper)
  acyclic: false                # true: any diagonal pair or single foot may swing next
  goal_tolerance: 0.12          # m, (stones) inside the trial's 0.25 m radius; planning.yaml: 0.25
  step_cost: 0.01               # m added per transition (ours: prefers fewer steps among ties)
  heuristic_weight: 1.2         # 1 = the paper's A* (optimal); > 1 = weighted A*, cost <= w x optimal
                                # (ours: a tiled floor has so many equal-cost stances that w = 1
                                # needs ~10^4 expansions per metre; 1.2 needs ~10^2)
  max_expansions: 4000          # A* expansions per plan
  max_nodes: 50000              # contact mode families stored per plan (preallocated)
  max_time_ms: 12.0             # wall-clock budget per plan; 0 = none (deterministic replay)

robots:
  go2:
    nominal_torso_height: 0.325 # m above the region along its normal (PARAMETERS.md)
    hip: [0.1934, 0.0465]       # m, LF hip (x, y) in the torso frame; others mirror (ROBOTS.md)
    torso_search:
      node_spacing: 0.12        # m, (stones) below the stones' 0.14 m spacing; planning.yaml: 0.25
      max_edge_distance: 0.40   # m, d^max_torso (ours: bridges the 0.25 m node lattice diagonally)
      local_search_radius: 1.25 # m, only regions this close (xy) to the robot become nodes
    foothold_search:
      max_swing_distance: 0.25  # m, d^max_swing
      stance:                   # ideal stance at stand-up and the relative error allowed
        ideal_width: 0.25       # m, w_ideal
        ideal_length: 0.35      # m, l_ideal
        max_width_error: 0.5    # |w - w_ideal| / w_ideal must stay below this
        max_length_error: 0.5   # |l - l_ideal| / l_ideal must stay below this
      reachability:             # eq. superquadrics, LF leg; the other legs mirror x and y
        semi_axes: [0.200, 0.150, 0.150]  # m, a b c
        exponents: [5.0, 5.0, 5.0]        # d e f
        centre: [0.225, 0.200, -0.275]    # m, (x0, y0, z0) from the nominal torso
  anymal_c:
    # The paper gives no ANYmal C planner numbers beyond the superquadrics; ours follow ROBOTS.md.
    nominal_torso_height: 0.55  # m (ROBOTS.md: base z 0.5-0.56 m in stance)
    hip: [0.2999, 0.104]        # m, LF HAA in the base (ROBOTS.md)
    torso_search:
      node_spacing: 0.30        # m (ours: scaled with the robot)
      max_edge_distance: 0.55   # m (ours)
      local_search_radius: 2.0  # m (ours)
    foothold_search:
      max_swing_distance: 0.35  # m (ours: scaled from the Go2's 0.25 with leg length)
      stance:
        # At stand-up (HAA 0, HFE +-0.45, KFE -+0.8) the URDF puts the feet at x +-0.434,
        # y +-0.301 from the base: width 0.60, length 0.87.
        ideal_width: 0.60
        ideal_length: 0.87
        # Ours: tighter than the Go2's 0.5, so that a 0.85 m wide stance (parallel beams, facing
        # along them: |0.85 - 0.60| / 0.60 = 0.42) is rejected and the robot turns sideways (length
        # 0.85 vs 0.87), as in the paper's demonstration.
        max_width_error: 0.3
        max_length_error: 0.3
      reachability:
        semi_axes: [0.35, 0.35, 0.20]
        exponents: [2.0, 2.0, 5.0]
        centre: [0.375, 0.375, -0.40]
