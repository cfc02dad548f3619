# The embedded default experiment: one trial, six robots (T, D and four F-robots), the paper's
# cardinality algorithm, worst-case D and T positions (opposite corners). `python
# run_experiment.py` runs exactly this; every key not given takes its default from
# swarm_nav/core/params.py (see docs/configuration.md).
name: default
seed: 1
repeats: 1
algorithms: [cardinality]
populations: [6]
placement:
  mode: lattice
  arrangements: [0]
arena:
  side_m: 2.0
medium:
  ir_range_m: 0.40
timing:
  control_period_s: 0.1
  time_limit_s: 600.0
runtime:
  record: true
