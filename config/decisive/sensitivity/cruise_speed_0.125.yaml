# The decisive study (issue 25), sensitivity of the algorithms' own parameters: one parameter
# off its default, everything else config/decisive/paper_2.53.yaml's (the seed included), can
# and cardinality only, 20 pairs a population: one look at 20 pairs (a fixed-sample v2
# evaluation, designed as such; docs/RULES_V2.md). The same (population, arrangement, repeat)
# has the placement and robot seeds of the primary run's trial, whose first 20 pairs of every
# population are this cell at the default value. Fixed, with its command, before any result
# of it existed.
#
# The parameter, controller.cruise_speed_mps:
# every robot's forward speed while walking or navigating. Default 0.10 m/s (78 % of the
# e-puck's top wheel speed, 0.129 m/s); 0.125 m/s is 25 % more (97 % of the top speed; double
# is not possible), so a correction while driving is cut by the wheel limit.
#
#   python run_experiment.py --until-decided --max-pairs 20 --looks 1 --jobs 2 \
#       --config config/decisive/sensitivity/cruise_speed_0.125.yaml \
#       --out runs/decisive_sens_cruise_speed_0.125
#   python run_experiment.py --resume runs/decisive_sens_cruise_speed_0.125 --jobs 2
name: decisive_sens_cruise_speed_0.125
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
  cruise_speed_mps: 0.125
runtime:
  backend: inprocess
  verify: 2
  record: false
