"""Pictures of one trial from its bag: the arena, every robot's trajectory coloured by role
(T red, D blue, F grey), start (open circle) and current position (disc of the robot's radius),
T and D labelled, and the IR links of one tick, as a PNG, or the whole run as an animated GIF.
With `by_mode`, each robot's disc shows what it was doing at that tick (the `behaviour` of its
/swarm/tx message: adaptive's cardinality or can, hoff_cardinality's beacons).

Everything comes from /world/state (metrics.load_trajectory); the arena size, robot radius and
IR range come from the trial's params.yaml when the bag sits in a trial directory
(`<trial>/bag/`), and the title from its trial.json; so does the arena's map (arena.map), whose
occupied cells are drawn as brown boxes (from the bag's /map when it has one, which both
backends record with a map, else from the map file). matplotlib's Agg canvas only: no display.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

from swarm_nav.core.types import TX_TOPIC, Behaviour, Role
from swarm_nav.record.metrics import Trajectory, iter_decoded, load_trajectory, trial_dir_of

ROLE_COLORS = {Role.T: "#d62020", Role.D: "#1f5fd6", Role.F: "#8a8a8a"}
LINK_COLOR = "#1fa34a"
OBSTACLE_COLOR = "#6b5640"  # a brown no other artist uses
# By mode: the algorithm colours of the plots for adaptive's two behaviours, purple beacons;
# FIXED and WALKER keep the role colour.
BEHAVIOUR_COLORS = {Behaviour.CARDINALITY: "#1f77b4", Behaviour.CAN: "#ff7f0e",
                    Behaviour.BEACON: "#9467bd"}
BEHAVIOUR_LABELS = {Behaviour.CARDINALITY: "adaptive: cardinality", Behaviour.CAN: "adaptive: can",
                    Behaviour.BEACON: "beacon"}
DEFAULT_SIDE_M = 2.0
DEFAULT_RADIUS_M = 0.037


@dataclass(frozen=True)
class TrialContext:
    arena_side_m: float | None = None
    robot_radius_m: float = DEFAULT_RADIUS_M
    ir_range_m: float | None = None
    title: str = ""
    map_path: str = ""  # arena.map: its obstacles are drawn
    obstacles: tuple[tuple[float, float, float, float], ...] = ()  # boxes, from the bag's /map


def load_behaviours(bag: str | os.PathLike[str], traj: Trajectory,
                    allow_incomplete: bool = False) -> np.ndarray:
    """behaviour[k, i]: the Behaviour robot traj.robot_ids[i] transmitted at traj.ticks[k]
    (-1 where the bag has no message of it for that tick)."""
    out = np.full((len(traj), len(traj.robot_ids)), -1, dtype=np.int16)
    rows = {int(tick): k for k, tick in enumerate(traj.ticks)}
    cols = {rid: i for i, rid in enumerate(traj.robot_ids)}
    for _, msg in iter_decoded(bag, [TX_TOPIC], allow_incomplete):
        k, i = rows.get(int(msg.tick)), cols.get(int(msg.sender_id))
        if k is not None and i is not None:
            out[k, i] = int(msg.behaviour)
    return out


def bag_obstacles(bag: str | os.PathLike[str], allow_incomplete: bool = False
                  ) -> tuple[tuple[float, float, float, float], ...]:
    """The boxes of the occupied cells of the bag's /map (the first one), () without it."""
    from swarm_nav.core.rosmap import OccupancyMap
    from swarm_nav.record.mapgrid import MAP_TOPIC

    for _, grid in iter_decoded(bag, [MAP_TOPIC], allow_incomplete):
        cells = np.asarray(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
        occupancy = OccupancyMap(cells, float(grid.info.resolution),
                                 float(grid.info.origin.position.x),
                                 float(grid.info.origin.position.y))
        return tuple(tuple(box) for box in occupancy.boxes().tolist())
    return ()


def trial_context(bag: str | os.PathLike[str]) -> TrialContext:
    trial_dir = trial_dir_of(bag)
    if trial_dir is None:
        return TrialContext()
    side = radius = ir_range = None
    map_path = ""
    try:
        world = yaml.safe_load((trial_dir / "params.yaml").read_text())["/world"]
        params = world["ros__parameters"]
        side = float(params["arena"]["side_m"])
        radius = float(params["robot"]["radius_m"])
        ir_range = float(params["medium"]["ir_range_m"])
        map_path = str(params["arena"].get("map") or "")
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        pass
    title = ""
    try:
        trial = json.loads((trial_dir / "trial.json").read_text())
        outcome = trial.get("outcome", "?")
        if outcome == "reached" and trial.get("time_to_target_s") is not None:
            outcome = f"reached T in {trial['time_to_target_s']:.1f} s"
        title = (f"{trial.get('trial_id', trial_dir.name)}: {outcome} "
                 f"({trial.get('algorithm', '?')}, {trial.get('population', '?')} robots)")
    except (OSError, ValueError, TypeError):
        title = trial_dir.name
    return TrialContext(side, radius or DEFAULT_RADIUS_M, ir_range, title, map_path)


def _arena_side(traj: Trajectory, ctx: TrialContext, radius: float) -> float:
    if ctx.arena_side_m:
        return ctx.arena_side_m
    # Not known: the smallest 0.1 m step that holds every recorded position.
    extent = float(np.nanmax(np.abs(traj.xy))) if np.isfinite(traj.xy).any() else 0.0
    return max(DEFAULT_SIDE_M, math.ceil((2 * (extent + radius)) * 10) / 10)


def _link_segments(traj: Trajectory, k: int) -> list[tuple[tuple[float, float], ...]]:
    """One segment per linked pair of tick k (a link heard both ways is drawn once)."""
    pairs = {tuple(sorted((int(s), int(r)))) for s, r in traj.links[k]} if traj.links else set()
    segments = []
    for a, b in sorted(pairs):
        if a in traj.robot_ids and b in traj.robot_ids:
            pa, pb = traj.xy[k, traj.index_of(a)], traj.xy[k, traj.index_of(b)]
            if np.isfinite(pa).all() and np.isfinite(pb).all():
                segments.append(((float(pa[0]), float(pa[1])), (float(pb[0]), float(pb[1]))))
    return segments


class _Scene:
    """The artists of one picture, updatable tick by tick (the GIF reuses them)."""

    def __init__(self, fig: Figure, traj: Trajectory, ctx: TrialContext,
                 light: bool = False, behaviours: np.ndarray | None = None) -> None:
        self.traj = traj
        self.behaviours = behaviours
        self.role_colors = [ROLE_COLORS.get(r, ROLE_COLORS[Role.F]) for r in traj.roles]
        radius = ctx.robot_radius_m
        side = _arena_side(traj, ctx, radius)
        ax = fig.add_subplot(1, 1, 1)
        self.ax = ax
        half = side / 2
        walls = Rectangle((-half, -half), side, side, fill=False, lw=2.0, ec="#333333")
        ax.add_patch(walls)
        boxes = list(ctx.obstacles)
        if not boxes and ctx.map_path:
            from swarm_nav.core.rosmap import load_map
            boxes = load_map(ctx.map_path).boxes().tolist()
        if boxes:
            for x0, y0, x1, y1 in boxes:
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc=OBSTACLE_COLOR, ec="none",
                                       zorder=1))
        pad = 0.04 * side
        ax.set_xlim(-half - pad, half + pad)
        ax.set_ylim(-half - pad, half + pad)
        ax.set_aspect("equal")
        if light:
            # Animation frames: axes ticks and the legend cost most of the drawing time.
            ax.set_axis_off()
            ax.text(0.0, -half - pad / 2, f"arena {side:g} m x {side:g} m", ha="center",
                    va="center", fontsize=7, color="#555555")
        else:
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.grid(True, lw=0.3, alpha=0.5)
        self.title = ctx.title
        self.heading = ax.set_title(ctx.title, fontsize=9)
        self.links = LineCollection([], colors=LINK_COLOR, linewidths=1.2, alpha=0.75, zorder=2)
        ax.add_collection(self.links)
        if ctx.ir_range_m and traj.ids_with_role(Role.T):
            t_xy = traj.xy[0, traj.index_of(traj.ids_with_role(Role.T)[0])]
            reach = Circle((float(t_xy[0]), float(t_xy[1])), ctx.ir_range_m, fill=False,
                           ls="--", lw=0.8, ec=ROLE_COLORS[Role.T], alpha=0.5)
            ax.add_patch(reach)
            reach.set_clip_path(walls)  # T's IR reach, inside the arena
        self.trails, self.discs, self.labels = [], [], []
        for i, (rid, role) in enumerate(zip(traj.robot_ids, traj.roles, strict=True)):
            color = ROLE_COLORS.get(role, ROLE_COLORS[Role.F])
            width, alpha = (1.6, 0.95) if role == Role.D else (1.0, 0.6)
            (trail,) = ax.plot([], [], color=color, lw=width, alpha=alpha, zorder=3)
            self.trails.append(trail)
            start = traj.xy[0, i]
            ax.plot([start[0]], [start[1]], "o", mfc="none", mec=color, ms=6, zorder=4)
            disc = Circle((float(start[0]), float(start[1])), radius, fc=color, ec="black",
                          lw=0.6, zorder=5)
            ax.add_patch(disc)
            self.discs.append(disc)
            name = role.name if role in (Role.T, Role.D) else str(rid)
            label = ax.text(float(start[0]), float(start[1]), name, zorder=6, ha="center",
                            va="center", fontsize=8 if role != Role.F else 6,
                            color="white", fontweight="bold")
            self.labels.append(label)
        if not light:
            handles = [Line2D([], [], color=ROLE_COLORS[r], lw=2, label=f"{r.name}-robot")
                       for r in (Role.T, Role.D, Role.F) if traj.ids_with_role(r)]
            handles.append(Line2D([], [], color=LINK_COLOR, lw=1.2, label="IR link"))
            if behaviours is not None:
                seen = set(np.unique(behaviours).tolist())
                handles.extend(Line2D([], [], color=BEHAVIOUR_COLORS[b], marker="o", ls="",
                                      label=BEHAVIOUR_LABELS[b])
                               for b in BEHAVIOUR_COLORS if int(b) in seen)
            ax.legend(handles=handles, loc="lower right", fontsize=7, framealpha=0.85)

    def show(self, k: int) -> None:
        traj = self.traj
        for i, trail in enumerate(self.trails):
            trail.set_data(traj.xy[: k + 1, i, 0], traj.xy[: k + 1, i, 1])
            p = traj.xy[k, i]
            if np.isfinite(p).all():
                self.discs[i].center = (float(p[0]), float(p[1]))
                self.labels[i].set_position((float(p[0]), float(p[1])))
            if self.behaviours is not None:
                code = int(self.behaviours[k, i])
                self.discs[i].set_facecolor(
                    BEHAVIOUR_COLORS.get(code, self.role_colors[i]))  # type: ignore[call-overload]
        segments = _link_segments(traj, k)
        self.links.set_segments(segments)
        now = (f"t = {traj.times_s[k]:.1f} s (tick {int(traj.ticks[k])}), "
               f"{len(segments)} IR link{'s' if len(segments) != 1 else ''}")
        self.heading.set_text(f"{self.title}\n{now}" if self.title else now)


def _figure(size_in: float, dpi: int) -> Figure:
    fig = Figure(figsize=(size_in, size_in), dpi=dpi, layout="tight")
    FigureCanvasAgg(fig)
    return fig


def render_png(traj: Trajectory, out: str | os.PathLike[str], ctx: TrialContext | None = None,
               time_s: float | None = None, size_in: float = 6.0, dpi: int = 100,
               behaviours: np.ndarray | None = None) -> int:
    """Write the picture at `time_s` (default: the last tick); returns the tick index shown.
    `behaviours` (load_behaviours): colour each disc by what the robot was doing."""
    if not len(traj):
        raise ValueError("the bag has no /world/state message: nothing to draw")
    k = traj.tick_index_at(time_s)
    fig = _figure(size_in, dpi)
    scene = _Scene(fig, traj, ctx or TrialContext(), behaviours=behaviours)
    scene.show(k)
    fig.savefig(out, dpi=dpi)
    return k


def gif_frames(n_ticks: int, every: int) -> list[int]:
    """Tick indices of the animation: every `every`-th tick, always ending on the last one."""
    if n_ticks <= 0:
        return []
    frames = list(range(0, n_ticks, max(1, every)))
    if frames[-1] != n_ticks - 1:
        frames.append(n_ticks - 1)
    return frames


def render_gif(traj: Trajectory, out: str | os.PathLike[str], ctx: TrialContext | None = None,
               fps: int = 10, every: int = 10, size_in: float = 4.5, dpi: int = 80,
               behaviours: np.ndarray | None = None) -> Sequence[int]:
    """Write the animation; returns the tick indices it shows (one frame each)."""
    if not len(traj):
        raise ValueError("the bag has no /world/state message: nothing to animate")
    frames = gif_frames(len(traj), every)
    fig = _figure(size_in, dpi)
    scene = _Scene(fig, traj, ctx or TrialContext(), light=True, behaviours=behaviours)
    scene.show(frames[-1])  # lay the figure out once, for the widest title, then freeze it
    fig.get_layout_engine().execute(fig)
    fig.set_layout_engine("none")
    # PillowWriter fed frame by frame: one draw per frame (FuncAnimation.save draws twice).
    writer = PillowWriter(fps=max(1, fps))
    with writer.saving(fig, str(out), dpi):
        for k in frames:
            scene.show(k)
            writer.grab_frame()
    return frames


def render_bag(bag: str | os.PathLike[str], out: str | os.PathLike[str],
               time_s: float | None = None, fps: int = 10, every: int = 10,
               arena_side_m: float | None = None, allow_incomplete: bool = False,
               by_mode: bool = False, map_path: str | os.PathLike[str] | None = None) -> dict:
    """PNG or GIF by the output's suffix; returns what was drawn (for the CLI's summary).

    `allow_incomplete`: draw the readable part of a bag whose recorder did not finish.
    `by_mode`: colour each robot by the behaviour it transmitted (load_behaviours).
    `map_path`: the arena's map, for a bag without a trial's params.yaml (rosmap.MapError, a
    ValueError, when it cannot be read)."""
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".gif"):
        raise ValueError(f"-o {out}: the output must end in .png or .gif")
    traj = load_trajectory(bag, allow_incomplete)
    ctx = trial_context(bag)
    if arena_side_m is not None:
        ctx = TrialContext(arena_side_m, ctx.robot_radius_m, ctx.ir_range_m, ctx.title,
                           ctx.map_path)
    if map_path is not None:
        ctx = TrialContext(ctx.arena_side_m, ctx.robot_radius_m, ctx.ir_range_m, ctx.title,
                           str(map_path))
    else:
        ctx = TrialContext(ctx.arena_side_m, ctx.robot_radius_m, ctx.ir_range_m, ctx.title,
                           ctx.map_path, bag_obstacles(bag, allow_incomplete))
    behaviours = load_behaviours(bag, traj, allow_incomplete) if by_mode else None
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".png":
        k = render_png(traj, path, ctx, time_s, behaviours=behaviours)
        return {"file": str(path), "tick": int(traj.ticks[k]), "time_s": float(traj.times_s[k]),
                "links": len(_link_segments(traj, k)), "robots": len(traj.robot_ids)}
    frames = render_gif(traj, path, ctx, fps, every, behaviours=behaviours)
    return {"file": str(path), "frames": len(frames), "robots": len(traj.robot_ids),
            "last_time_s": float(traj.times_s[frames[-1]])}
