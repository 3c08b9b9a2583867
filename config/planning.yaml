# Foothold planning (paper Sec. V-A..V-C): the guiding torso A* and the contact-mode-family A*.
# Every key is documented in README-planning.md (meaning, unit, range). Numbers from
# ../shared/PARAMETERS.md ("Planner", the authors' Go2 configuration); where we chose, the comment
# says so. Read by modules/planning/torso_search and modules/planning/foothold_search.

torso_search:
  yaw_step: 0.392699081698724   # rad, Delta gamma_torso = pi/8: 16 yaw nodes per region over -pi..pi
  max_yaw_difference: 0.392699081698724  # rad, Delta gamma^max_torso on an edge (ours: one yaw step)
  yaw_weight: 1.0               # m per rad: edge weight = distance + yaw_weight * |yaw difference|
  max_expansions: 20000         # A* expansions per plan (a 300-region graph has 4800 nodes)
  max_time_ms: 1.5              # wall-clock budget per plan; 0 = none (deterministic replay)

foothold_search:
  gait: standing_trot           # standing_trot | trot | static_walk: the swing-set cycle
  acyclic: false                # true: any diagonal pair or single foot may swing next
  acyclic_when_stuck: true      # ours: where the gait's swing sets lead nowhere from a stance for
                                # stuck_time, plan again acyclically (a sheared or twisted stance has
                                # no diagonal step, one foot at a time straightens it; README-planning.md)
  stuck_time: 1.0               # s, [0, 60]: most such plans are transient (the next regions update
                                # leads on); retrying those at once made ANYmal C fall on the ramped beam
  torso_placement: normal       # normal: mean foothold + h_nom along the mean normal (the paper);
                                # gravity: that torso moved horizontally over the mean foothold (ours,
                                # README-planning.md; tried: ANYmal C 17/30 -> 12/30, docs/benchmark.md)
  goal_tolerance: 0.25          # m, nominal torso within this of q_LG ends the search (local)
  final_goal_tolerance: 0.12    # m, the same where q_LG is the global goal (ours: 0.25 is the trial's
                                # goal radius on the measured torso, a few cm off the nominal one:
                                # robots stopped 0.26-0.3 m short of the goal)
  step_cost: 0.01               # m added per transition (ours: prefers fewer steps among ties)
  stance_cost: 0.05             # m per m of the feet sideways off the ideal stance (ours; 0 = the paper)
  yaw_cost: 0.05                # m per rad of heading change between stances (ours; 0 = the paper)
  max_heading_error: 0.5        # rad, a stance's heading at most this off q_LG's yaw, or turning toward
                                # it; 0 = any (the paper). Ours: ANYmal C's stalls on beams and stones
                                # stood 1.0-1.35 rad off q_LG's yaw (docs/benchmark.md)
  sync_cost: 0.5                # m per m of difference between two swing feet's steps (ours; 0 = the paper)
  min_clearance: 0.02           # m, a touchdown lies this far inside its region (ours: the swing TO's margin;
                                # 0.03 left the Go2 no candidate on the small superpixel regions of
                                # stones, beams and landings: plans 'out of reach', the robot stood)
  heuristic_weight: 1.2         # 1 = the paper's A* (optimal); > 1 = weighted A*, cost <= w x optimal
                                # (ours: a tiled floor has so many equal-cost stances that w = 1
                                # needs ~10^4 expansions per metre; 1.2 needs ~10^2)
  max_expansions: 3000          # A* expansions per plan (ours: 4000 took 35-80 ms a plan on ANYmal C worlds)
  max_nodes: 50000              # contact mode families stored per plan (preallocated)
  max_time_ms: 12.0             # wall-clock budget per plan; 0 = none (deterministic replay)

robots:
  go2:
    nominal_torso_height: 0.325 # m above the region along its normal (PARAMETERS.md)
    hip: [0.1934, 0.0465]       # m, LF hip (x, y) in the torso frame; others mirror (ROBOTS.md)
    torso_search:
      node_spacing: 0.25        # m, torso nodes closer than this to an earlier one are merged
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
        # a, b the authors'; c ours (their 0.150 with z0 -0.275 reached 0.20 m up and 0.10 m down
        # from the nominal stance: the pegboard's 0.2 m step down was out of reach).
        semi_axes: [0.200, 0.150, 0.220]  # m, a b c
        exponents: [5.0, 5.0, 5.0]        # d e f
        # x0, y0 the authors'; z0 ours: -nominal_torso_height, centred on the stance's own ground
        # (the IK check of the swing TO's kinematics decides what a leg really reaches).
        centre: [0.225, 0.200, -0.325]    # m, (x0, y0, z0) from the nominal torso
    swing_to:                   # one stance transition of the swing TO (Sec. V-D: t_f = 0.5 s)
      horizon: 0.5              # s
      liftoff: 0.1              # s into it the swing feet lift off
      touchdown: 0.4            # s: they touch down
      apex: 0.08                # m above the higher end (legged_control's)
      repeat_tolerance: 0.01    # m and rad: the repeat of the last failed transition fails at once (ours)
  anymal_c:
    # The paper gives no ANYmal C planner numbers beyond the superquadrics; ours follow ROBOTS.md
    # and the robot YAML's nominal stance (tests/planning/planning_config_test.cpp checks them).
    nominal_torso_height: 0.578 # m, the robot YAML's nominal base height (feet on the ground)
    hip: [0.2999, 0.104]        # m, LF HAA in the base (ROBOTS.md)
    torso_search:
      node_spacing: 0.30        # m (ours: scaled with the robot)
      max_edge_distance: 0.55   # m (ours)
      local_search_radius: 2.0  # m (ours)
      # Ours (the paper: none): q_LG is the nearest node with a steppable region within 0.15 m
      # and 0.4 m of height (the 0.36 m pegboard blocks) half the stance width either side; a
      # node over the 0.25 m ledge beside a ramp has its outer side over the pit.
      stance_fit_radius: 0.15   # m; 0 = off
      stance_fit_height: 0.40   # m
    foothold_search:
      max_swing_distance: 0.35  # m (ours: scaled from the Go2's 0.25 with leg length)
      # Ours (the paper: any): both torsos of a diagonal swing within this of the stance feet's
      # line, so that the CoM's pendulum about that line starts near it; without it the ramp
      # tipped ANYmal C off its diagonals (docs/benchmark.md, third session of 2026-12-24).
      max_support_offset: 0.08  # m; 0 = any (the paper)
      stance:
        # The nominal stance of robots/anymal_c.yaml (HAA 0, HFE +-0.52, KFE -+0.8): feet at
        # x +-0.396, y +-0.301 from the base, so width 0.60 and length 0.79 (the paper: the ideal
        # stance is the one taken at stand-up).
        ideal_width: 0.60
        ideal_length: 0.79
        # Ours: tighter than the Go2's 0.5, so that a 0.85 m wide stance (parallel beams, facing
        # along them: |0.85 - 0.60| / 0.60 = 0.42) is rejected and the robot turns sideways (length
        # 0.85 vs 0.79), as in the paper's demonstration.
        max_width_error: 0.3
        # Ours: a stance may narrow to 0.33 m (w_ideal 0.60 is wider than the 0.5 m beams: with
        # 0.3 both ways the feet had 4 cm of play there, and stances sheared and stalled). 0.5
        # (0.30 m) fails the parallel-beams scene: its 0.15 m tiles then give so many 0.30 m
        # stances that the first plan heads for a dead end (docs/benchmark.md).
        max_narrowing: 0.45
        max_length_error: 0.3
      reachability:
        # a, b the paper's; c ours: 0.38 reaches the pegboard's 0.30-0.36 m blocks from the ground
        # and back down (the paper's 0.20 stopped the robot at the first block); the IK check of
        # the swing TO's kinematics decides what a leg really reaches.
        semi_axes: [0.35, 0.35, 0.38]
        exponents: [2.0, 2.0, 5.0]      # the paper's
        # x0, y0 the paper's; z0 ours: -nominal_torso_height, so the volume is centred on the
        # ground under a nominal stance (the paper's -0.40 with c = 0.20 reached 0.02 m below a
        # 0.578 m torso's own ground at most: no step down was ever reachable).
        centre: [0.375, 0.375, -0.578]
    swing_to:
      # Ours: a 0.4 s swing in a 0.6 s transition (the paper's 0.5 s has a 0.3 s swing): lifting a
      # foot 0.13 m onto a stair in 0.3 s drove the 7.5 rad/s knees past 9 rad/s.
      horizon: 0.6
      liftoff: 0.1
      touchdown: 0.5
      apex: 0.08
      repeat_tolerance: 0.01    # m and rad (ours; see the Go2's)
