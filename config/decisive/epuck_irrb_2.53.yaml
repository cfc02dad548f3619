# The decisive study (issue 25): the primary run's setting with the e-puck's measured
# range-and-bearing noise instead of the ideal medium (medium.preset epuck_irrb: range from a
# log-normal received intensity, at most 5 receptions a tick; docs/REPRODUCTION_SETUP.md, "A
# noisy medium from the hardware"). Everything else, the seed included, is
# config/decisive/paper_2.53.yaml's, so each trial has the placement and robot seeds of the
# primary run's trial of the same (population, arrangement, repeat). Judged by
# docs/RULES_V2.md; fixed, with its command, before any result of it existed.
#
#   python run_experiment.py --config config/decisive/epuck_irrb_2.53.yaml --until-decided \
#       --max-pairs 300 --looks 5 --jobs 2 --out runs/decisive_epuck_irrb_2.53
#   python run_experiment.py --resume runs/decisive_epuck_irrb_2.53 --jobs 2
name: decisive_epuck_irrb_2.53
seed: 25
repeats: 1  # not used: --until-decided adds whole repeats of every arrangement, batch by batch
algorithms: [can, cardinality, random_walk_homing, hoff_cardinality, adaptive]
populations: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
placement:
  mode: lattice
  max_arrangements: 4
  arrangements: all
arena:
  side_m: 2.53
medium:
  ir_range_m: 0.40
  preset: epuck_irrb  # no bearing noise or loss on top: neither source gives a figure
timing:
  control_period_s: 0.1
  time_limit_s: 600.0
runtime:
  backend: inprocess
  verify: 4
  record: false
