# The decisive study (issue 25), its primary run: the paper's setting (the derived 2.53 m arena,
# the paper's 0.4 m IR range, 3 to 12 robots) with can and cardinality, the no-relaying floor
# random_walk_homing, and beyond the paper hoff_cardinality and adaptive (its v1 parameters, the
# code's defaults), all on the same seeds. Run as a sequential study until each population's
# claim is decided, judged by the pre-registered rules of docs/RULES_V2.md (analysis v2), at
# most 300 pairs a population in 5 looks. Fixed, with its command, before any result of it
# existed: a later change is a new, named config. docs/DECISIVE_STUDY.md lists the study.
#
#   python run_experiment.py --config config/decisive/paper_2.53.yaml --until-decided \
#       --max-pairs 300 --looks 5 --jobs 2 --out runs/decisive_paper_2.53
#   python run_experiment.py --resume runs/decisive_paper_2.53 --jobs 2   # a later session
name: decisive_paper_2.53
# A seed no earlier run used (v1: 1, 2 and 3): these are new trials. Every decisive config at
# 2.53 m shares it, so a (population, arrangement, repeat) has the same placement and robot
# seeds in each of them (common random numbers across the configs).
seed: 25
repeats: 1  # not used: --until-decided adds whole repeats of every arrangement, batch by batch
algorithms: [can, cardinality, random_walk_homing, hoff_cardinality, adaptive]
populations: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
placement:
  mode: lattice
  # Four arrangements per population (two at 3 robots), as the v1 study: a batch is one repeat
  # of every arrangement, the looks at 60, 120, 180, 240 and 300 pairs.
  max_arrangements: 4
  arrangements: all
arena:
  # sqrt(12 pi) x 0.40 m + 2 x 0.037 m = 2.530 m (docs/REPRODUCTION_SETUP.md).
  side_m: 2.53
medium:
  ir_range_m: 0.40  # the paper's 40 cm; an ideal medium (no noise, no loss)
timing:
  control_period_s: 0.1  # 10 control steps per second (docs/architecture.md §5.1)
  time_limit_s: 600.0  # as v1; RULES_V2's tau: a timeout enters at the limit, never dropped
runtime:
  backend: inprocess
  verify: 10  # a sample of the trials run again as processes, compared tick by tick
  record: false
