# The study's algorithms in the cluttered arena (config/maps/cluttered.yaml, written by bench/make_maps.py):
#
#   python run_experiment.py --config config/maps/run_cluttered.yaml --out runs/maps_cluttered --jobs 2
#
# The 2 m arena of the built-in square; D and T at its free corners, F-robots on the free
# lattice sites (swarm_nav/experiment/placement.py).
name: maps_cluttered
seed: 29
repeats: 5
algorithms: [random_walk, random_walk_homing, can, cardinality, hoff_cardinality, adaptive]
populations: [3, 6, 9, 12]
arena:
  side_m: 2.0
  map: cluttered.yaml
placement:
  mode: lattice
  max_arrangements: 4
timing:
  time_limit_s: 600.0
runtime:
  backend: inprocess
