robots:
  anymal_c:
    mpc: {friction: 0.4, iterations: 2}
gaits:
  trot:
    period: 0.6
    modes:
      - {until: 0.3, contact: [RF, LH]}
      - {until: 0.6, contact: [LF, RH]}
