"""Trial pictures from a trajectory: what is drawn, and the animation's frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from PIL import Image

from swarm_nav.analysis import render
from swarm_nav.core.types import Behaviour, Role
from swarm_nav.record.metrics import Trajectory


def trajectory(n_ticks: int = 25) -> Trajectory:
    ticks = np.arange(n_ticks)
    xy = np.zeros((n_ticks, 3, 2))
    xy[:, 0] = (0.8, 0.8)  # T
    xy[:, 1, 0] = np.linspace(-0.8, 0.7, n_ticks)  # D drives along the diagonal
    xy[:, 1, 1] = np.linspace(-0.8, 0.7, n_ticks)
    xy[:, 2] = (-0.5, 0.5)  # F
    links = [np.array([[0, 1], [1, 0], [2, 1]]) if k == n_ticks - 1 else np.zeros((0, 2), int)
             for k in range(n_ticks)]
    return Trajectory(ticks, ticks * 0.1, (0, 1, 2), (Role.T, Role.D, Role.F), xy,
                      np.zeros((n_ticks, 3)), np.ones((n_ticks, 3), bool), links)


def colour_pixels(path: Path, colour: str) -> int:
    with Image.open(path) as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    rgb = np.round(np.array(to_rgb(colour)) * 255).astype(int)
    return int(np.all(pixels == rgb, axis=1).sum())


def test_links_heard_both_ways_are_drawn_once() -> None:
    traj = trajectory()
    segments = render._link_segments(traj, len(traj) - 1)
    assert len(segments) == 2  # {0, 1} and {1, 2}
    assert render._link_segments(traj, 0) == []


def test_png_shows_every_role_in_its_colour(tmp_path: Path) -> None:
    out = tmp_path / "t.png"
    k = render.render_png(trajectory(), out, render.TrialContext(2.0, 0.037, 0.4, "test"))
    assert k == 24
    with Image.open(out) as image:
        assert image.size == (600, 600)
    for role in (Role.T, Role.D, Role.F):
        assert colour_pixels(out, render.ROLE_COLORS[role]) > 50, role


def test_png_by_mode_fills_discs_with_the_behaviour_colour(tmp_path: Path) -> None:
    traj = trajectory()
    behaviours = np.zeros((len(traj), 3), dtype=np.int16)  # T fixed
    behaviours[:, 1] = Behaviour.CARDINALITY
    behaviours[-1, 1] = Behaviour.CAN  # D switched at the last tick
    behaviours[:, 2] = Behaviour.BEACON
    plain, by_mode = tmp_path / "plain.png", tmp_path / "mode.png"
    ctx = render.TrialContext(2.0, 0.037, 0.4, "test")
    render.render_png(traj, plain, ctx)
    render.render_png(traj, by_mode, ctx, behaviours=behaviours)
    can, beacon = (render.BEHAVIOUR_COLORS[b] for b in (Behaviour.CAN, Behaviour.BEACON))
    assert colour_pixels(plain, can) == 0 and colour_pixels(plain, beacon) == 0
    assert colour_pixels(by_mode, can) > 50 and colour_pixels(by_mode, beacon) > 50
    assert colour_pixels(by_mode, render.ROLE_COLORS[Role.T]) > 50  # FIXED keeps its role colour


def test_png_at_a_chosen_time(tmp_path: Path) -> None:
    assert render.render_png(trajectory(), tmp_path / "t.png", time_s=1.0) == 10


def test_gif_frames_subsample_and_end_on_the_last_tick(tmp_path: Path) -> None:
    assert render.gif_frames(25, 10) == [0, 10, 20, 24]
    assert render.gif_frames(21, 10) == [0, 10, 20]
    assert render.gif_frames(1, 10) == [0]
    assert render.gif_frames(0, 10) == []
    out = tmp_path / "t.gif"
    frames = render.render_gif(trajectory(), out, every=5, fps=5)
    with Image.open(out) as image:
        assert image.format == "GIF"
        assert image.n_frames == len(frames) == 6  # ticks 0, 5, 10, 15, 20 and the last, 24
        assert image.size == (360, 360)


def test_context_from_a_trial_directory(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    (tmp_path / "params.yaml").write_text(
        "/world:\n  ros__parameters:\n    arena: {side_m: 3.0}\n    robot: {radius_m: 0.05}\n"
        "    medium: {ir_range_m: 0.3}\n")
    (tmp_path / "trial.json").write_text(
        '{"trial_id": "x-1", "outcome": "reached", "time_to_target_s": 12.34, '
        '"algorithm": "can", "population": 5}')
    ctx = render.trial_context(tmp_path / "bag")
    assert (ctx.arena_side_m, ctx.robot_radius_m, ctx.ir_range_m) == (3.0, 0.05, 0.3)
    assert ctx.title == "x-1: reached T in 12.3 s (can, 5 robots)"
    (tmp_path / "elsewhere" / "bag").mkdir(parents=True)
    assert render.trial_context(tmp_path / "elsewhere" / "bag") == render.TrialContext()


def test_arena_side_inferred_when_unknown() -> None:
    traj = trajectory()
    assert render._arena_side(traj, render.TrialContext(), 0.037) == 2.0
    traj.xy[3, 2] = (1.6, 0.0)
    assert render._arena_side(traj, render.TrialContext(), 0.037) == 3.3


def test_a_maps_obstacles_are_drawn(tmp_path: Path) -> None:
    from swarm_nav.resources import config_file

    plain, mapped = tmp_path / "plain.png", tmp_path / "map.png"
    render.render_png(trajectory(), plain, render.TrialContext(2.0, 0.037, 0.4, "test"))
    render.render_png(trajectory(), mapped, render.TrialContext(
        2.0, 0.037, 0.4, "test", str(config_file("maps/two_rooms.yaml"))))
    assert colour_pixels(plain, render.OBSTACLE_COLOR) == 0
    # The wall across the middle: 4 cm x 1.7 m of a 2 m arena drawn about 500 px wide.
    assert colour_pixels(mapped, render.OBSTACLE_COLOR) > 500


def test_the_obstacles_of_an_in_process_bag_are_drawn_from_its_map_topic(tmp_path: Path) -> None:
    from swarm_nav.experiment.config import load_experiment
    from swarm_nav.experiment.inprocess import run_trial
    from swarm_nav.experiment.simbag import SimBag
    from swarm_nav.experiment.sweep import trial_specs
    from swarm_nav.resources import config_file

    experiment = load_experiment(config_file("maps/run_two_rooms.yaml"),
                                 ["algorithms=[can]", "populations=[3]"])
    spec = trial_specs(experiment)[0]
    bag = SimBag(tmp_path / "bag", spec.roster, spec.world.timing.control_period_s,
                 spec.world.arena.map)
    run_trial(spec.world, spec.controller, spec.roster, spec.seed, max_ticks=20, tap=bag)
    bag.close()
    boxes = render.bag_obstacles(tmp_path / "bag")
    assert len(boxes) == 2  # the wall above and below the door
    out = tmp_path / "t.png"
    render.render_bag(tmp_path / "bag", out)
    assert colour_pixels(out, render.OBSTACLE_COLOR) > 500
