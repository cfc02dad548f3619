"""swarm-nav render on the bags of a real recorded sweep: PNG and animated GIF."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image
from rosbags.highlevel import AnyReader
from tools_runs import complete_trial, swarm_nav, sweep_run, tool_env

from swarm_nav.analysis.render import ROLE_COLORS, gif_frames


@pytest.fixture(scope="module")
def reached(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return complete_trial(sweep_run(tmp_path_factory), "reached")


@pytest.fixture(scope="module")
def env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return tool_env(tmp_path_factory.mktemp("render_tools"))


def states(bag: Path) -> dict[int, object]:
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == "/world/state"]
        return {s.tick: s for s in (reader.deserialize(raw, c.msgtype)
                                    for c, _, raw in reader.messages(connections=connections))}


def undirected_links(state) -> int:
    return len({tuple(sorted((lk.sender_id, lk.receiver_id))) for lk in state.links})


def role_pixels(path: Path) -> dict[str, int]:
    with Image.open(path) as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    counts = {}
    for role, colour in ROLE_COLORS.items():
        rgb = np.round(np.array(to_rgb(colour)) * 255).astype(int)
        counts[role.name] = int(np.all(pixels == rgb, axis=1).sum())
    return counts


def test_png_of_the_final_tick(reached: dict, env, tmp_path: Path) -> None:
    out = tmp_path / "trial.png"
    done = swarm_nav(["render", reached["bag"], "-o", str(out)], env)
    assert done.returncode == 0, done.stderr
    final = states(Path(reached["bag"]))[reached["ticks"]]
    assert (f"{len(final.robots)} robots at t = {reached['sim_duration_s']:.1f} s "
            f"(tick {reached['ticks']}), {undirected_links(final)} IR links") in done.stdout
    with Image.open(out) as image:
        assert image.format == "PNG" and image.size == (600, 600)
    assert all(n > 0 for n in role_pixels(out).values())  # T, D and F discs are drawn
    assert 10_000 < out.stat().st_size < 300_000


def test_png_at_a_chosen_time(reached: dict, env, tmp_path: Path) -> None:
    at_s = round(reached["sim_duration_s"] / 2, 1)
    done = swarm_nav(["render", reached["bag"], "-o", str(tmp_path / "mid.png"), "--time",
                      str(at_s)], env)
    assert done.returncode == 0, done.stderr
    tick = int(re.search(r"\(tick (\d+)\)", done.stdout)[1])
    mid = states(Path(reached["bag"]))[tick]
    assert abs(mid.header.stamp.sec + mid.header.stamp.nanosec * 1e-9 - at_s) < 1e-9
    assert f"{undirected_links(mid)} IR links" in done.stdout


def test_gif_has_one_frame_per_sampled_tick(reached: dict, env, tmp_path: Path) -> None:
    out = tmp_path / "trial.gif"
    done = swarm_nav(["render", reached["bag"], "-o", str(out), "--every", "20", "--fps", "5"],
                     env)
    assert done.returncode == 0, done.stderr
    expected = gif_frames(reached["ticks"] + 1, 20)
    with Image.open(out) as image:
        assert image.format == "GIF"
        assert image.n_frames == len(expected)
        assert image.size == (360, 360)
        assert image.info["duration"] == 1000 / 5  # ms per frame
    assert f"{len(expected)} frames" in done.stdout


def test_render_refuses_other_formats(reached: dict, env, tmp_path: Path) -> None:
    done = swarm_nav(["render", reached["bag"], "-o", str(tmp_path / "x.jpg")], env)
    assert done.returncode == 2 and ".png or .gif" in done.stderr
