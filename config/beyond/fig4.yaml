# Beyond the paper (issue 13, part 3): the two new algorithms on the paper's Fig. 4 protocol.
# Everything but `algorithms` (and `name`) is config/paper_fig4.yaml's, seed included: the
# trial of (population, arrangement, run) has the same robot seed and the same placement as in
# runs/paper_fig4, so `swarm-nav report` pairs these trials with that run's can and cardinality
# trials (same setting, same seed: a common-random-numbers comparison across the two runs).
# Fixed before any result of adaptive or hoff_cardinality was seen (issue 12, "Honesty"); the
# controller parameters are the defaults, whose reasons are in docs/algorithms.md.
#
#   python run_experiment.py --config config/beyond/fig4.yaml --out runs/beyond_fig4 --jobs 2
name: beyond_fig4
seed: 1
repeats: 10
algorithms: [adaptive, hoff_cardinality]
populations: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
placement:
  mode: lattice
  max_arrangements: 4
  arrangements: all
arena:
  side_m: 2.53
medium:
  ir_range_m: 0.40
timing:
  control_period_s: 0.1
  time_limit_s: 600.0
runtime:
  backend: inprocess
  verify: 4
  record: false
