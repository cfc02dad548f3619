# The decisive study (issue 25): the CAN ablation again, at the paper's setting. The v1 ablation
# (docs/ablation_can.md) ran in the default experiment's 2 m arena; this is the same design
# (can and cardinality, the faithful default against each of the four departures from
# Ducatelle et al.'s rules on its own and all four together, 4, 6, 9 and 12 robots, 32 pairs a
# cell: 8 repeats of the four arrangements) in the derived 2.53 m arena at the paper's 0.4 m
# range, on the decisive study's seed (the faithful cells are the primary run's first 32 pairs,
# bit for bit). bench/can_ablation.py runs it and pairs every departure with the faithful
# default through swarm_nav/analysis/paired.py: a pair with an error trial on either side is
# left out, as everywhere else, not counted at the limit. Fixed, with its command, before any
# result of it existed.
#
#   python bench/can_ablation.py --config config/decisive/can_ablation_2.53.yaml --workers 2
#   (run again, the same command resumes: the trials done are kept in
#   docs/decisive_can_ablation_2.53_trials.csv; the table is docs/decisive_can_ablation_2.53.md)
name: decisive_can_ablation_2.53
seed: 25
repeats: 8
algorithms: [can, cardinality]
populations: [4, 6, 9, 12]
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
  backend: inprocess  # the bench runs every trial in process (experiment/inprocess.py)
  verify: 0
  record: false
