"""Occupancy maps in the ROS map_server format (what nav2's map_saver and every ROS mapping tool
write): a YAML file naming an image and how to read its pixels.

    image: room.pgm          # relative to the YAML file
    resolution: 0.05         # metres per pixel
    origin: [-1.0, -1.0, 0.0]  # x, y, yaw of the lower-left pixel's lower-left corner
    occupied_thresh: 0.65
    free_thresh: 0.196
    negate: 0
    mode: trinary            # trinary (the default), scale or raw

The pixels are read exactly as nav2's map_server reads them (nav2_map_server/src/map_io.cpp):
a pixel of value v (0..255, the mean of its colour channels) has occupancy probability
p = (255 - v) / 255, or v / 255 with `negate`; it is occupied when p > occupied_thresh, free
when p < free_thresh, unknown otherwise. In `scale` mode a pixel that is not
opaque is unknown and the values between the thresholds (map_server's scaled 1..99) count as
unknown here; in `raw` mode the value itself is the occupancy in percent (above 100 unknown),
thresholded the same way (x 100). Row 0 of the image is the top of the map, the largest y.

Only the yaw 0 maps are accepted: swarm_nav's arena is axis-aligned (a map with a rotated
origin is rejected naming the key). Pure numpy and PyYAML; PNG through Pillow when installed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

FREE, UNKNOWN, OCCUPIED = 0, -1, 100  # nav_msgs/OccupancyGrid's values
_MODES = ("trinary", "scale", "raw")


class MapError(ValueError):
    """A map that cannot be used, one line naming the file and the problem."""


@dataclass(frozen=True)
class OccupancyMap:
    """cells[r, c]: FREE, UNKNOWN or OCCUPIED, row 0 at the BOTTOM (lowest y), so that cell
    (r, c) covers x in origin_x + [c, c + 1) * resolution, y in origin_y + [r, r + 1) *
    resolution (the OccupancyGrid data order: row-major from the origin)."""

    cells: np.ndarray  # (rows, cols) int8
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    source: str = ""

    @property
    def rows(self) -> int:
        return int(self.cells.shape[0])

    @property
    def cols(self) -> int:
        return int(self.cells.shape[1])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the map in metres."""
        r = self.resolution_m
        return (self.origin_x_m, self.origin_y_m, self.origin_x_m + self.cols * r,
                self.origin_y_m + self.rows * r)

    def cell_of(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(row, col, inside) of points: inside False where a point lies off the map."""
        col = np.floor((np.asarray(x, dtype=np.float64) - self.origin_x_m) / self.resolution_m)
        row = np.floor((np.asarray(y, dtype=np.float64) - self.origin_y_m) / self.resolution_m)
        inside = (col >= 0) & (col < self.cols) & (row >= 0) & (row < self.rows)
        return row.astype(np.intp), col.astype(np.intp), inside

    def boxes(self) -> np.ndarray:
        """(B, 4) x0, y0, x1, y1 of axis-aligned boxes covering exactly the occupied cells:
        runs of occupied cells along each row, merged with the identical runs of the rows
        above (a greedy rectangle cover), so an open room's walls are a few boxes, not a
        shape per cell."""
        occupied = self.cells == OCCUPIED
        open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
        rects: list[tuple[int, int, int, int]] = []  # r0, r1 (exclusive), c0, c1 (exclusive)
        for r in range(self.rows + 1):
            runs = set(_runs(occupied[r])) if r < self.rows else set()
            for run in [k for k in open_runs if k not in runs]:
                rects.append((open_runs.pop(run), r, run[0], run[1]))
            for run in sorted(runs):
                open_runs.setdefault(run, r)
        rects.sort()
        res, ox, oy = self.resolution_m, self.origin_x_m, self.origin_y_m
        out = np.array([(ox + c0 * res, oy + r0 * res, ox + c1 * res, oy + r1 * res)
                        for r0, r1, c0, c1 in rects], dtype=np.float64)
        return out.reshape(-1, 4)


def _runs(row: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of every run of True in a 1-D bool array."""
    padded = np.concatenate(([False], row, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _number(meta: dict, key: str, source: Path, default: float | None = None) -> float:
    if key not in meta:
        if default is None:
            raise MapError(f"{source}: map key {key!r} is missing")
        return default
    value = meta[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MapError(f"{source}: map key {key!r} must be a finite number, got {value!r}")
    return float(value)


def load_map(path: str | Path) -> OccupancyMap:
    """Read a map_server YAML and its image; MapError names the problem."""
    source = Path(path)
    try:
        meta = yaml.safe_load(source.read_text())
    except OSError as exc:
        raise MapError(f"{source}: cannot read the map file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise MapError(f"{source}: not valid YAML ({exc})") from None
    if not isinstance(meta, dict):
        raise MapError(f"{source}: a map file is a mapping of keys (image, resolution, ...)")
    known = {"image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate", "mode"}
    unknown = sorted(set(meta) - known)
    if unknown:
        raise MapError(f"{source}: unknown map key {unknown[0]!r}; allowed: "
                       f"{', '.join(sorted(known))}")
    image = meta.get("image")
    if not isinstance(image, str) or not image:
        raise MapError(f"{source}: map key 'image' must name the image file")
    resolution = _number(meta, "resolution", source)
    if not resolution > 0.0:
        raise MapError(f"{source}: map key 'resolution' must be > 0 m per pixel, got "
                       f"{resolution}")
    origin = meta.get("origin")
    if (not isinstance(origin, list) or len(origin) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool)
                       and math.isfinite(v) for v in origin)):
        raise MapError(f"{source}: map key 'origin' must be [x, y, yaw], three finite numbers")
    if origin[2] != 0:
        raise MapError(f"{source}: map key 'origin': yaw {origin[2]} is not supported (the "
                       "arena is axis-aligned; use yaw 0)")
    occupied_thresh = _number(meta, "occupied_thresh", source, 0.65)
    free_thresh = _number(meta, "free_thresh", source, 0.196)
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not 0.0 <= value <= 1.0:
            raise MapError(f"{source}: map key {key!r} must be in [0, 1], got {value}")
    if free_thresh > occupied_thresh:
        raise MapError(f"{source}: map key 'free_thresh' {free_thresh} is above "
                       f"occupied_thresh {occupied_thresh}")
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapError(f"{source}: map key 'negate' must be 0 or 1, got {negate!r}")
    mode = meta.get("mode", "trinary")
    if mode not in _MODES:
        raise MapError(f"{source}: map key 'mode' {mode!r}; allowed: {', '.join(_MODES)}")
    image_path = Path(image) if Path(image).is_absolute() else source.parent / image
    gray, alpha = read_image(image_path, source)
    cells = classify(gray, alpha, mode=mode, negate=bool(negate),
                     occupied_thresh=occupied_thresh, free_thresh=free_thresh)
    return OccupancyMap(cells[::-1].copy(), resolution, float(origin[0]), float(origin[1]),
                        str(source))


def classify(gray: np.ndarray, alpha: np.ndarray | None = None, *, mode: str = "trinary",
             negate: bool = False, occupied_thresh: float = 0.65,
             free_thresh: float = 0.196) -> np.ndarray:
    """map_server's reading of an image (rows top to bottom, as stored): int8 cells."""
    value = np.asarray(gray, dtype=np.float64)
    cells = np.full(value.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":  # the value is the occupancy in percent; above 100 unknown
        known = value <= 100.0
        cells[known & (value < 100.0 * free_thresh)] = FREE
        cells[known & (value > 100.0 * occupied_thresh)] = OCCUPIED
        return cells
    occ = value / 255.0 if negate else (255.0 - value) / 255.0
    cells[occ < free_thresh] = FREE
    cells[occ > occupied_thresh] = OCCUPIED
    if alpha is not None and mode == "scale":  # map_server: a transparent pixel is unknown
        cells[np.asarray(alpha) < 255.0] = UNKNOWN
    return cells


def read_image(path: Path, source: Path | str = "") -> tuple[np.ndarray, np.ndarray | None]:
    """(gray (H, W) 0..255, alpha or None) of a PGM (P2/P5, 8 or 16 bit) or, through Pillow, a
    PNG or any image Pillow reads; colour channels are averaged as map_server does."""
    if not path.is_file():
        raise MapError(f"{source}: map image {str(path)!r} does not exist")
    data = path.read_bytes()
    if data[:2] in (b"P2", b"P5"):
        return _read_pgm(data, path, source), None
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow is a dependency of matplotlib
        raise MapError(f"{source}: map image {path.name}: only PGM is readable without "
                       "Pillow") from None
    try:
        with Image.open(path) as img:
            img.load()
            bands = img.getbands()
            array = np.asarray(img.convert("RGBA" if "A" in bands else "RGB"),
                               dtype=np.float64)
    except (OSError, ValueError) as exc:
        raise MapError(f"{source}: map image {path.name}: cannot read it ({exc})") from None
    if "A" in bands:
        return array[..., :3].mean(axis=2), array[..., 3]
    return array.mean(axis=2), None


def _read_pgm(data: bytes, path: Path, source: Path | str) -> np.ndarray:
    tokens: list[bytes] = []
    pos = 2
    # Header: width, height, maxval, separated by whitespace, with # comments.
    while len(tokens) < 3:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise MapError(f"{source}: map image {path.name}: truncated PGM header")
        tokens.append(data[start:pos])
    try:
        width, height, maxval = (int(t) for t in tokens)
    except ValueError:
        raise MapError(f"{source}: map image {path.name}: bad PGM header") from None
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise MapError(f"{source}: map image {path.name}: bad PGM size or maxval")
    if data[:2] == b"P5":
        body = data[pos + 1:]
        dtype = np.dtype(">u2" if maxval > 255 else "u1")
        need = width * height * dtype.itemsize
        if len(body) < need:
            raise MapError(f"{source}: map image {path.name}: {len(body)} bytes of pixels, "
                           f"{need} needed")
        pixels = np.frombuffer(body[:need], dtype=dtype).astype(np.float64)
    else:
        text = re_comments(data[pos:])
        try:
            pixels = np.array([int(v) for v in text.split()], dtype=np.float64)
        except ValueError:
            raise MapError(f"{source}: map image {path.name}: bad P2 pixel") from None
        if pixels.size < width * height:
            raise MapError(f"{source}: map image {path.name}: {pixels.size} pixels, "
                           f"{width * height} needed")
        pixels = pixels[:width * height]
    # Scaled to 0..255 as map_server's image loader does for any maxval.
    return (pixels * (255.0 / maxval)).reshape(height, width)


def re_comments(data: bytes) -> bytes:
    """ASCII PGM pixel text without its # comments."""
    return b"\n".join(line.split(b"#", 1)[0] for line in data.splitlines())


def write_pgm(path: Path, gray: np.ndarray) -> None:
    """A P5 PGM of an (H, W) 0..255 image, rows top to bottom (for the example maps and
    tests)."""
    gray = np.asarray(gray, dtype=np.uint8)
    header = f"P5\n{gray.shape[1]} {gray.shape[0]}\n255\n".encode()
    path.write_bytes(header + gray.tobytes())
