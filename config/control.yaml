# The controllers' tunables per robot (paper Sec. VII-B, the centroidal MPC). Every key is
# documented in README-control.md (meaning, unit, range). Read by modules/control/mpc
# (load_mpc_config); keys not here keep the defaults of modules/control/mpc/mpc.hpp.
robots:
  go2:
    mpc:
      friction: 0.3           # mu of the MPC's friction cones about the surface normal (legged_control's)
      iterations: 1           # SQP iterations per MPC update (the paper, legged_control: one)
      swing_clearance: 0.05   # m, a swing's foot bottom over the terrain between its ends (ours)
    monitor:
      # Ours: a transient fault (a knee past its rate limit on a step up, a burst of stale
      # snapshots) holds the stance; once nothing is active and the robot is settled and at rest
      # this long, the walk resumes, at most max_resumes times per run.
      resume_after: 0.5       # s
      max_resumes: 5
      # Ours: no good depth frame for this long (dropped by the camera task's depth_check,
      # perception.yaml, or none at all) stands the robot until the stream is back.
      depth_timeout: 0.3      # s
  anymal_c:
    mpc:
      # legged_control's, as the Go2's. Tried 0.5 (docs/benchmark.md): with the torso placed along
      # gravity the ramps crossed (3/3) but the beams, stones and stairs lost more (14/30 against
      # 17/30); with the paper's placement the ramp still fell (0 of 3).
      friction: 0.3
      iterations: 1
      swing_clearance: 0.05   # m (ours, as the Go2's)
      # Ours: a swing whose quintic asks more vertical foot speed than this follows the swing TO's
      # height (planned within 0.8 x the 7.5 rad/s joint limits, about 1.6 m/s up a step). A 0.3 m
      # step up in 0.4 s asks 3.6 m/s of the quintic and drove the knees to 9-14 rad/s; a 5 cm
      # stair asks 1.2 m/s and keeps its own profile (docs/benchmark.md, 2026-12-25, second session).
      max_swing_speed: 2.0    # m/s
    monitor:
      resume_after: 0.5       # s (ours, as the Go2's)
      max_resumes: 5
      depth_timeout: 0.3      # s
