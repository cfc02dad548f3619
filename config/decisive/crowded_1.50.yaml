# The decisive study (issue 25): claim (c), "congestion affects our algorithm much more
# adversely", where congestion is certain: the 1.5 m arena (the smallest side of the v1
# sensitivity grid, the reading "twelve robots on a square lattice at range": 1.46 m,
# docs/REPRODUCTION_SETUP.md) with 10 to 16 robots, whose IR discs cover the reachable area
# (1.426 m)^2 2.5 to 4 times over. can and cardinality only. Claim (c)'s verdict is the pool
# 10-12's; 13 to 16 are units of their own (docs/RULES_V2.md). Fixed, with its command, before
# any result of it existed.
#
#   python run_experiment.py --config config/decisive/crowded_1.50.yaml --until-decided \
#       --max-pairs 300 --looks 5 --jobs 2 --out runs/decisive_crowded_1.50
#   python run_experiment.py --resume runs/decisive_crowded_1.50 --jobs 2
name: decisive_crowded_1.50
seed: 25
repeats: 1  # not used: --until-decided adds whole repeats of every arrangement, batch by batch
algorithms: [can, cardinality]
populations: [10, 11, 12, 13, 14, 15, 16]
placement:
  mode: lattice
  max_arrangements: 4
  arrangements: all
arena:
  side_m: 1.5
medium:
  ir_range_m: 0.40
timing:
  control_period_s: 0.1
  time_limit_s: 600.0
runtime:
  backend: inprocess
  verify: 4
  record: false
