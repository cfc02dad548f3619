# Written by bench/make_maps.py (open_2m); the map_server format.
image: open_2m.pgm
resolution: 0.02
origin: [-1.0, -1.0, 0.0]
occupied_thresh: 0.65
free_thresh: 0.196
negate: 0
mode: trinary
