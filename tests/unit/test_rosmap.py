"""The map_server map loader (swarm_nav/core/rosmap.py): nav2's reading of the pixels, the
image orientation, the box cover of the occupied cells and the errors naming the problem."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_nav.core.rosmap import FREE, OCCUPIED, UNKNOWN, MapError, load_map, write_pgm


def _write(tmp_path, gray, name="m", **meta):
    write_pgm(tmp_path / f"{name}.pgm", np.asarray(gray, dtype=np.uint8))
    fields = {"image": f"{name}.pgm", "resolution": 0.1, "origin": [-0.2, -0.1, 0.0],
              "occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0}
    fields.update(meta)
    lines = [f"{k}: {v}" for k, v in fields.items() if v is not None]
    path = tmp_path / f"{name}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_pixels_read_as_map_server_reads_them(tmp_path):
    # Values around both thresholds: p = (255 - v) / 255.
    # p > 0.65  <=> v < 89.25;  p < 0.196 <=> v > 205.02.
    gray = [[0, 89, 90, 205, 206, 254]]
    m = load_map(_write(tmp_path, gray))
    assert m.cells.tolist() == [[OCCUPIED, OCCUPIED, UNKNOWN, UNKNOWN, FREE, FREE]]
    negated = load_map(_write(tmp_path, gray, name="n", negate=1))
    # p = v / 255: occupied above 165.75, free below 49.98.
    assert negated.cells.tolist() == [[FREE, UNKNOWN, UNKNOWN, OCCUPIED, OCCUPIED, OCCUPIED]]


def test_row_zero_of_the_image_is_the_top(tmp_path):
    gray = np.full((3, 2), 254)
    gray[0, 1] = 0  # top-right pixel occupied
    m = load_map(_write(tmp_path, gray))
    assert m.extent == pytest.approx((-0.2, -0.1, 0.0, 0.2))
    row, col, inside = m.cell_of(np.array([-0.05]), np.array([0.15]))  # top-right cell
    assert inside[0] and m.cells[row[0], col[0]] == OCCUPIED
    assert (m.cells == OCCUPIED).sum() == 1
    assert m.boxes()[0].tolist() == pytest.approx([-0.1, 0.1, 0.0, 0.2]) and len(m.boxes()) == 1


def test_ascii_pgm_and_png_give_the_same_cells(tmp_path):
    pil = pytest.importorskip("PIL.Image")
    gray = np.array([[0, 128, 255], [255, 0, 10]], dtype=np.uint8)
    pil.fromarray(gray).save(tmp_path / "p.png")
    (tmp_path / "a.pgm").write_text("P2\n# a comment\n3 2\n255\n0 128 255\n255 0 10\n")
    base = "resolution: 0.5\norigin: [0, 0, 0]\n"
    (tmp_path / "p.yaml").write_text("image: p.png\n" + base)
    (tmp_path / "a.yaml").write_text("image: a.pgm\n" + base)
    binary = load_map(_write(tmp_path, gray, name="b"))
    assert load_map(tmp_path / "p.yaml").cells.tolist() == binary.cells.tolist()
    assert load_map(tmp_path / "a.yaml").cells.tolist() == binary.cells.tolist()


def test_boxes_cover_exactly_the_occupied_cells(tmp_path):
    rng = np.random.default_rng(5)
    gray = np.where(rng.random((40, 30)) < 0.3, 0, 254)
    gray[5:25, 3:20] = 0  # a block: one box, not 340 cells
    m = load_map(_write(tmp_path, gray))
    boxes = m.boxes()
    assert len(boxes) < (m.cells == OCCUPIED).sum() / 2
    covered = np.zeros(m.cells.shape, dtype=int)
    for x0, y0, x1, y1 in boxes:
        c0, c1 = round((x0 + 0.2) / 0.1), round((x1 + 0.2) / 0.1)
        r0, r1 = round((y0 + 0.1) / 0.1), round((y1 + 0.1) / 0.1)
        covered[r0:r1, c0:c1] += 1
    assert covered.max() == 1  # no overlap
    assert ((covered == 1) == (m.cells == OCCUPIED)).all()


@pytest.mark.parametrize(("meta", "named"), [
    ({"image": "absent.pgm"}, "does not exist"),
    ({"resolution": 0}, "'resolution'"),
    ({"resolution": "fine"}, "'resolution'"),
    ({"occupied_thresh": 1.5}, "'occupied_thresh'"),
    ({"free_thresh": -0.1}, "'free_thresh'"),
    ({"free_thresh": 0.9}, "'free_thresh'"),
    ({"origin": "[0, 0]"}, "'origin'"),
    ({"origin": [0, 0, 0.5]}, "yaw"),
    ({"mode": "fancy"}, "'mode'"),
    ({"negate": 2}, "'negate'"),
    ({"colour": 1}, "unknown map key 'colour'"),
])
def test_bad_maps_name_the_problem(tmp_path, meta, named):
    path = _write(tmp_path, [[0, 254]], **meta)
    with pytest.raises(MapError, match=named.replace("[", r"\[")):
        load_map(path)


def test_missing_file_and_truncated_image(tmp_path):
    with pytest.raises(MapError, match="cannot read the map file"):
        load_map(tmp_path / "nothing.yaml")
    (tmp_path / "t.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(3))
    (tmp_path / "t.yaml").write_text("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapError, match="3 bytes of pixels, 16 needed"):
        load_map(tmp_path / "t.yaml")
