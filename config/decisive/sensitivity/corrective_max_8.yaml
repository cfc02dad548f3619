# The decisive study (issue 25), sensitivity of the algorithms' own parameters: one parameter
# off its default, everything else config/decisive/paper_2.53.yaml's (the seed included), can
# and cardinality only, 20 pairs a population: one look at 20 pairs (a fixed-sample v2
# evaluation, designed as such; docs/RULES_V2.md). The same (population, arrangement, repeat)
# has the placement and robot seeds of the primary run's trial, whose first 20 pairs of every
# population are this cell at the default value. Fixed, with its command, before any result
# of it existed.
#
# The parameter, controller.corrective_max_s:
# cardinality's corrective move, the longest it steers back toward the stored position of its
# lower-cardinality neighbour. Default 4 s (a 1 s turn, then 0.3 m of driving); 8 s doubles it
# (0.7 m after the turn). can makes no corrective move: its trials are the primary run's.
#
#   python run_experiment.py --until-decided --max-pairs 20 --looks 1 --jobs 2 \
#       --config config/decisive/sensitivity/corrective_max_8.yaml \
#       --out runs/decisive_sens_corrective_max_8
#   python run_experiment.py --resume runs/decisive_sens_corrective_max_8 --jobs 2
name: decisive_sens_corrective_max_8
seed: 25
repeats: 1  # not used: --until-decided runs 20 pairs a population (10 repeats at 3 robots)
algorithms: [can, cardinality]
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
controller:
  corrective_max_s: 8.0
runtime:
  backend: inprocess
  verify: 2
  record: false
