"""Writes the example arenas of config/maps/ (map_server YAML + PGM, 2 cm a pixel, the 2 m arena
centred at the origin), so that each map is reproducible from this file:

    python bench/make_maps.py            # rewrites config/maps/*.pgm and *.yaml

- open_2m: every cell free, the built-in 2 m square exactly (the same trajectories, bit for bit:
  tests/unit/test_map_arenas.py).
- two_rooms: a 4 cm wall across the middle (x = 0) with a 30 cm door at y in [-0.15, 0.15]; D
  and T in the corners of different rooms, so every path between them goes through the door.
- cluttered: sixteen 10 cm square pillars on a jittered 4 x 4 grid (seeded), the D and T
  corners kept clear: the line of sight between neighbours breaks often, as in Ducatelle et
  al.'s arenas with obstacles.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from swarm_nav.core.rosmap import write_pgm  # noqa: E402

RES = 0.02
SIDE = 2.0
PIXELS = round(SIDE / RES)
FREE, OCCUPIED = 254, 0


def _cells(x0: float, x1: float) -> slice:
    return slice(round((x0 + SIDE / 2) / RES), round((x1 + SIDE / 2) / RES))


def _fill(grid: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> None:
    """Occupy the box [x0, x1) x [y0, y1) (grid rows bottom up; flipped when written)."""
    grid[_cells(y0, y1), _cells(x0, x1)] = OCCUPIED


def open_2m() -> np.ndarray:
    return np.full((PIXELS, PIXELS), FREE, dtype=np.uint8)


def two_rooms() -> np.ndarray:
    grid = open_2m()
    _fill(grid, -0.02, -1.0, 0.02, -0.15)
    _fill(grid, -0.02, 0.15, 0.02, 1.0)
    return grid


def cluttered() -> np.ndarray:
    grid = open_2m()
    rng = np.random.default_rng(2013)  # Ducatelle et al.'s year: any fixed seed would do
    for gx in range(4):
        for gy in range(4):
            if (gx, gy) in ((0, 0), (3, 3)):
                continue  # D's and T's corners
            cx = -0.75 + 0.5 * gx + rng.uniform(-0.1, 0.1)
            cy = -0.75 + 0.5 * gy + rng.uniform(-0.1, 0.1)
            cx, cy = round(cx / RES) * RES, round(cy / RES) * RES
            _fill(grid, cx - 0.05, cy - 0.05, cx + 0.05, cy + 0.05)
    return grid


MAPS = {"open_2m": open_2m, "two_rooms": two_rooms, "cluttered": cluttered}


def write(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, make in MAPS.items():
        write_pgm(folder / f"{name}.pgm", make()[::-1])  # image row 0 is the top
        (folder / f"{name}.yaml").write_text(
            f"# Written by bench/make_maps.py ({name}); the map_server format.\n"
            f"image: {name}.pgm\nresolution: {RES}\norigin: [{-SIDE / 2}, {-SIDE / 2}, 0.0]\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\nmode: trinary\n")


if __name__ == "__main__":
    write(ROOT / "config" / "maps")
    print("wrote", ", ".join(MAPS))
