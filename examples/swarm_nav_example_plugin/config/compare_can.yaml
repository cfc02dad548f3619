# gradient_follower beside can (docs/plugins.md): 3, 6 and 9 robots, two arrangements each,
# three repeats, in-process (the same bits as real robot processes, much faster).
name: gradient_vs_can
seed: 7
repeats: 3
algorithms: [can, gradient_follower]
populations: [3, 6, 9]
placement: {max_arrangements: 2}
plugins:
  gradient_follower: {speed_mps: 0.10, heading_gain: 3.0}
runtime: {backend: inprocess, record: false}
