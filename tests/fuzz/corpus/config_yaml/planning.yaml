torso_search: {yaw_step: 0.4, max_yaw_difference: 0.4, yaw_weight: 1.0, max_expansions: 100, max_time_ms: 0}
foothold_search: {gait: trot, acyclic: true, torso_placement: gravity, goal_tolerance: 0.2, max_expansions: 50}
robots:
  go2:
    nominal_torso_height: 0.3
    hip: [0.19, 0.05]
    torso_search: {node_spacing: 0.2, max_edge_distance: 0.4, local_search_radius: 1.0}
    foothold_search:
      max_swing_distance: 0.2
      stance: {ideal_width: 0.25, ideal_length: 0.35, max_width_error: 0.5, max_length_error: 0.5}
      reachability: {semi_axes: [0.2, 0.15, 0.2], exponents: [5, 5, 5], centre: [0.2, 0.2, -0.3]}
    swing_to: {horizon: 0.5, liftoff: 0.1, touchdown: 0.4, apex: 0.08}
  anymal_c:
    nominal_torso_height: 0.5
    torso_search: {node_spacing: 0.3}
