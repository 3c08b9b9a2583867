# The controllers' tunables per robot (paper Sec. VII-B, the centroidal MPC). Every key is
# documented in README-control.md (meaning, unit, range). Read by modules/control/mpc
# (load_mpc_config); keys not here keep the defaults of modules/control/mpc/mpc.hpp.
robots:
  go2:
    mpc:
      friction: 0.3           # mu of the MPC's friction cones about the surface normal (legged_control's)
      iterations: 1           # SQP iterations per MPC update (the paper, legged_control: one)
  anymal_c:
    mpc:
      # legged_control's, as the Go2's. Tried 0.5 (docs/benchmark.md): the ramps crossed (3/3) but
      # the beams, stones and stairs lost more (14/30 against 17/30).
      friction: 0.3
      iterations: 1
