#!/usr/bin/env bash
# A trial runner for the benchmark's test: runs the trial command it is given, except that the
# S-MPC trial of seed 2 on short_step dies by SIGSEGV (a crash the benchmark must record and survive).
args=" $* "
if [[ "$args" == *" --method smpc "* && "$args" == *"short_step.yaml "* && "$args" == *" --seed 2 "* ]]; then
  kill -SEGV $$
fi
exec "$@"
