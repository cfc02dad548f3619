# The decisive study (issue 25): `adaptive` with its thresholds derived for the 2.53 m arena and
# a density window shorter than the shortest trial the geometry allows. A new config: the v1
# adaptive (the code's defaults, derived for the 2 m arena) stays as it was and runs in
# config/decisive/paper_2.53.yaml. can and cardinality run here too, on the primary run's seed
# and design, so this run pairs adaptive with them on its own trials (the report pools runs by
# setting, and the adaptive parameters are part of the setting); can and cardinality do not
# read the adaptive_* parameters, so their trials are the primary run's, bit for bit, and the
# runner stops each population where the primary run stops it. Fixed, with its command and the
# derivation below, before any result of it existed; nothing in it comes from a trial.
#
#   python run_experiment.py --config config/decisive/adaptive_2.53.yaml --until-decided \
#       --max-pairs 300 --looks 5 --jobs 2 --out runs/decisive_adaptive_2.53
#   python run_experiment.py --resume runs/decisive_adaptive_2.53 --jobs 2
#
# The thresholds (the v1 derivation of docs/algorithms.md, "adaptive", with the arena side
# L = 2.53 m instead of 2 m). A robot placed uniformly in the square has a given other robot
# within the IR range r = 0.4 m with probability p = pi rho^2 - (8/3) rho^3 + rho^4 / 2,
# rho = r / L = 0.1581: p = 0.07853 - 0.01054 + 0.00031 = 0.06830 (2 m: 0.1051). A forager of
# an N-robot swarm hears N - 2 emitting others (D is silent), (N - 2) p on average: 0.273 at
# N = 6 and 0.478 at N = 9, the ends of the paper's "comparable" range. So: to can above 0.48,
# back to cardinality below 0.27. (The v1 thresholds, 0.42 and 0.74, are at 2.53 m the mean
# density of 8.1 and 12.8 robots: the v1 adaptive's mean estimate crosses 0.74 only above 12
# robots there.)
#
# The window and the dwell. The shortest trial the geometry allows: D and T centres 0.15 m from
# both walls of opposite corners are sqrt(2) (2.53 - 0.30) = 3.154 m apart, D touches T at
# 2 x 0.037 + 0.01 = 0.084 m, so D drives at least 3.07 m, 30.7 s at the 0.10 m/s cruise speed.
# No switch comes before the window has filled, and the next not before the dwell has passed:
# with the v1 rule dwell = window / 2, window + dwell <= 30.7 s gives a window of at most
# 20.5 s: 20 s, dwell 10 s (v1: 60 s and 30 s, longer than the shortest trial). The price is
# noise: a neighbour stays in range about 4 s (0.4 m at 0.10 m/s), so 20 s is about 5
# independent looks; at the band's centre (a mean of 0.375 heard, Poisson SD 0.61) the
# estimate's SD is about 0.61 / sqrt(5) = 0.27, more than the band (0.205). Inside the
# band either mode is as good by the paper's own reading, and the dwell allows at most one
# switch every 10 s.
name: decisive_adaptive_2.53
seed: 25
repeats: 1  # not used: --until-decided adds whole repeats of every arrangement, batch by batch
algorithms: [can, cardinality, adaptive]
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
  adaptive_sparse_below: 0.27
  adaptive_dense_above: 0.48
  adaptive_window_s: 20.0
  adaptive_dwell_s: 10.0
runtime:
  backend: inprocess
  verify: 4
  record: false
