# Beyond the paper (issue 13, part 3): the two new algorithms over the arena-side grid of the
# sensitivity study. Everything but `algorithms` (and `name`) is
# config/sensitivity/side_1.50.yaml's, seed 3 included: `swarm-nav report` pairs these trials
# with runs/sens_side_1.50's can and cardinality trials of the same (population, arrangement,
# run). Fixed before any result of adaptive or hoff_cardinality was seen; the controller
# parameters are the defaults (docs/algorithms.md).
#
#   python run_experiment.py --config config/beyond/side_1.50.yaml \
#       --out runs/beyond_side_1.50 --jobs 2
name: beyond_side_1.50
seed: 3
repeats: 5
algorithms: [adaptive, hoff_cardinality]
populations: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
placement:
  mode: lattice
  max_arrangements: 4
  arrangements: all
arena:
  side_m: 1.50
medium:
  ir_range_m: 0.40
timing:
  control_period_s: 0.1
  time_limit_s: 600.0
runtime:
  backend: inprocess
  verify: 2
  record: false
