"""CPU time of one in-process trial tick (world + every controller + validation), per robot count,
against the Chipmunk substeps of the same ticks.

    python bench/inprocess_tick.py [--ticks 2000] [--rounds 5] [--robots 6 12 24]
                                   [--repeats 1] [--layout paper|large] [--against CHECKOUT]
                                   [--parts]

Runs experiment.inprocess.run_trial (no tap: what a sweep's in-process trial costs) on a
cardinality spec (arrangement 0, repeat 0) of each population, for at most --ticks ticks, and
prints the median over --rounds of:
- tick: process_time per tick (CPU time, so a busy machine skews it less than wall time);
- physics: the CPU time of pymunk's substeps (the Chipmunk steps of ArenaPhysics.advance, timed
  with thread_time around its substep loop in the same run; the timer's two calls, about 2 us a
  tick on this machine, count in the tick, not in the physics);
- tick / physics: issue 26's target ratio (at most 2.5 at 12 robots, 2 at 48);
- RTF: simulated time over wall time of the same run.
At 12, 48 and 1,000 robots it also prints issue 26's target and whether it was met (1,000
robots: RTF >= 2x and, with --against today's main, a speed-up >= 1.5x).
Layouts: `paper` (default) is config/paper_fig4.yaml, lattice placement, its arena widened past
12 robots to keep the paper's density (2.53 m per 12 robots); `large` is bench/large_swarms.py's
(the default config, 2 m per 12 robots, lattice placement). swarm_nav comes from the checkout
this script lives in, whatever is installed.

--repeats R runs R repeats (seeds) of the spec in each round and divides their CPU time by their
ticks: a change that alters the trajectories (e.g. the random streams) alters what one trial
costs, and averaging over seeds keeps that apart from the cost of the code.

--against loads a second checkout's swarm_nav (e.g. an export of main) into the same process
and alternates the two round by round, so both see the same machine load; it prints both
medians and the median of the per-round ratios (this checkout / the other) and its inverse,
the speed-up.

--parts prints where this checkout's tick goes, after the rounds: for each of the main methods
of the world, the medium, the sensors, the bus and the controllers, one more run with that
method alone wrapped in a timer (its inclusive CPU time per tick, thread_time, less what the
timer measures around a call that does nothing; the least of --parts-runs runs), and the
garbage collector's share (wall time of its passes) in unwrapped runs. With --parts it also
prints the floor: what a tick would cost with a world that costs nothing but its physics
(Chipmunk's substeps, setting the twists and reading the bodies back) and the controllers
(T, D and every F, which the robot code keeps as readable Python), over the substeps: no
change to the world's own code can bring the tick / physics ratio below it.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _swarm_nav_modules() -> list[str]:
    return [m for m in sys.modules if m == "swarm_nav" or m.startswith("swarm_nav.")]


class Runner:
    """One checkout's swarm_nav, imported on its own (modules of another checkout set aside)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._own: dict[str, object] = {}  # this checkout's swarm_nav modules, by name
        with self.active():
            self.modules = {name: importlib.import_module(f"swarm_nav.{name}") for name in (
                "experiment.config", "experiment.sweep", "experiment.inprocess",
                "world.physics", "world.world", "world.medium", "world.proximity",
                "world.crowding", "world.referee", "controllers.robots", "core.validation")}
        self._load = self.modules["experiment.config"].load_experiment
        self._specs = self.modules["experiment.sweep"].trial_specs
        self._run = self.modules["experiment.inprocess"].run_trial
        self.physics_ns = 0
        self._time_physics(self.modules["world.physics"].ArenaPhysics)

    @contextlib.contextmanager
    def active(self):
        """This checkout's swarm_nav in sys.modules (and its root on sys.path) while the block
        runs: code that imports lazily (the algorithm registry loads its entry points by
        module name) must find this checkout's modules, not the other's."""
        for name in _swarm_nav_modules():
            del sys.modules[name]
        sys.modules.update(self._own)
        sys.path.insert(0, str(self.root))
        try:
            yield
        finally:
            sys.path.remove(str(self.root))
            self._own = {name: sys.modules.pop(name) for name in _swarm_nav_modules()}

    def _time_physics(self, physics) -> None:
        """ArenaPhysics.advance with its substep loop timed (the same calls, in the same order:
        both checkouts' advance() is the loop over self._substep, then self._read_state())."""
        clock = time.thread_time_ns
        runner = self

        def advance(self) -> None:
            substep, dt = self._substep, self._dt
            started = clock()
            for _ in range(self._substeps):
                substep(dt)
            runner.physics_ns += clock() - started
            self._read_state()

        physics.advance = advance

    def specs_for(self, population: int, repeats: int = 1, layout: str = "paper") -> list:
        with self.active():
            return self._specs_for(population, repeats, layout)

    def _specs_for(self, population: int, repeats: int, layout: str) -> list:
        if layout == "paper":
            # The paper_fig4 arena holds 12 robots at its density; scale its area with the count.
            config = self.root / "config" / "paper_fig4.yaml"
            side = 2.53 * math.sqrt(max(population, 12) / 12)
        else:  # bench/large_swarms.py's: the default config, 2 m per 12 robots
            config, side = None, 2.0 * math.sqrt(population / 12)
        experiment = self._load(config, [
            f"populations=[{population}]", "algorithms=[cardinality]", f"repeats={repeats}",
            f"arena.side_m={side:.3f}", "placement.mode=lattice", "placement.max_arrangements=1",
            "runtime.backend=inprocess"])
        return self._specs(experiment)[:repeats]

    def measure(self, specs, ticks: int) -> dict:
        """CPU ms per tick, physics CPU ms per tick and the real-time factor of one round."""
        with self.active():
            return self._measure(specs, ticks)

    def _measure(self, specs, ticks: int) -> dict:
        self.physics_ns = 0
        wall = time.perf_counter()
        started = time.process_time()
        total, sim = 0, 0.0
        for spec in specs:
            result = self._run(spec.world, spec.controller, spec.roster, spec.seed,
                               max_ticks=ticks)
            total += result.ticks
            sim += result.sim_time_s
        cpu = time.process_time() - started
        wall = time.perf_counter() - wall
        return {"tick_ms": 1e3 * cpu / total, "physics_ms": 1e-6 * self.physics_ns / total,
                "rtf": sim / wall}

    PARTS = (
        ("world.world", "World", "advance", "world.advance (all of the world's step)"),
        ("world.physics", "ArenaPhysics", "drive", "  physics.drive (set the twists)"),
        ("world.physics", "ArenaPhysics", "_read_state", "  physics read-back"),
        ("world.world", "World", "_geometry", "  geometry"),
        ("world.crowding", "CrowdingMeter", "observe_contacts", "  crowding contacts"),
        ("world.medium", "IrMedium", "deliver", "  medium.deliver"),
        ("world.medium", "IrMedium", "_package", "    receptions built"),
        ("world.world", "World", "_make_frames", "  frames (rays, crowding, SensorFrames)"),
        ("world.proximity", "ProximitySensors", "read_with_sources", "    proximity rays"),
        ("world.crowding", "CrowdingMeter", "observe_frame", "    crowding frame"),
        ("world.referee", "Referee", "judge", "  referee"),
        ("world.world", "World", "sense", "world.sense"),
        ("world.world", "World", "unwrapped_poses", "poses kept"),
        ("experiment.inprocess", None, "_replies", "bus and controllers"),
        ("experiment.inprocess", None, "sanitize_frames", "  validation (sanitize_frames)"),
        ("controllers.robots", "ForagerController", "step", "  controllers F"),
        ("controllers.robots", "SeekerController", "step", "  controllers D"),
        ("controllers.robots", "TargetController", "step", "  controllers T"),
    )

    def parts(self, specs, ticks: int, runs: int = 3) -> tuple[dict, dict, int, float]:
        """Inclusive CPU per tick (us) of the tick's main parts: `runs` more runs per part,
        with that part alone wrapped in a timer (so no part's time includes another's timer),
        and the least of them (load on the machine only ever adds)."""
        with self.active():
            return self._parts(specs, ticks, runs)

    def _parts(self, specs, ticks: int, runs: int) -> tuple[dict, dict, int, float]:
        # CPU time, not wall time: on a loaded machine a long call's wall time includes the
        # time the process waited for a core. thread_time costs about 1 us a call here; what a
        # wrapped no-op measures (calibrated) is taken off every call.
        clock = time.thread_time_ns
        overhead = _timer_overhead_ns(clock)
        per_tick: dict[str, float] = {}
        counts: dict[str, float] = {}
        total = 0
        for module, cls, name, label in self.PARTS:
            owner = self.modules[module] if cls is None else getattr(self.modules[module], cls)
            raw = owner.__dict__.get(name)
            if raw is None:
                continue  # not in this checkout
            fn = getattr(owner, name)
            spent = [0, 0]

            def timed(*args, fn=fn, spent=spent, **kwargs):
                started = clock()
                try:
                    return fn(*args, **kwargs)
                finally:
                    spent[0] += clock() - started
                    spent[1] += 1

            setattr(owner, name, staticmethod(timed) if isinstance(raw, staticmethod) else timed)
            best, physics = math.inf, math.inf
            try:
                for _ in range(runs):
                    spent[:] = [0, 0]
                    total = self._ticks(specs, ticks)
                    best = min(best, (spent[0] - overhead * spent[1]) / total / 1e3)
                    physics = min(physics, self.physics_ns / total / 1e3)
            finally:
                setattr(owner, name, raw)
            per_tick[label] = best
            counts[label] = spent[1] / total
            if name == "drive":
                per_tick["  physics substeps (Chipmunk)"] = physics
        gc_ns = [0, 0]

        def on_gc(phase, info):
            if phase == "start":
                gc_ns[1] = time.perf_counter_ns()
            else:
                gc_ns[0] += time.perf_counter_ns() - gc_ns[1]

        gc.callbacks.append(on_gc)
        cpu = math.inf
        try:
            for _ in range(runs):
                started = time.process_time()
                total = self._ticks(specs, ticks)
                cpu = min(cpu, time.process_time() - started)
        finally:
            gc.callbacks.remove(on_gc)
        per_tick["garbage collector (wall)"] = gc_ns[0] / runs / total / 1e3
        return per_tick, counts, total, 1e6 * cpu / total

    def _ticks(self, specs, ticks: int) -> int:
        self.physics_ns = 0
        return sum(self._run(s.world, s.controller, s.roster, s.seed, max_ticks=ticks).ticks
                   for s in specs)


# The parts a tick cannot do without, whatever the world's own code costs (see --parts).
FLOOR_PARTS = ("  physics.drive (set the twists)", "  physics substeps (Chipmunk)",
               "  physics read-back", "  controllers F", "  controllers D", "  controllers T")


def floor_line(population: int, per_tick: dict[str, float]) -> str:
    """The floor of the tick / physics ratio: FLOOR_PARTS over the substeps."""
    floor = sum(per_tick.get(label, 0.0) for label in FLOOR_PARTS)
    physics = per_tick["  physics substeps (Chipmunk)"]
    target = PHYSICS_RATIO_TARGETS.get(population)
    against = "" if target is None else f" (the target: {target:g})"
    return (f"{population:4d} robots: floor (physics, twists, read-back and controllers; a world "
            f"costing nothing else) {floor:.1f} us, {floor / physics:.2f} x the substeps"
            f"{against}")


# Issue 26's targets: the tick at most this many times its physics, by population; at 1,000
# robots at least 2x real time and 1.5 times the other checkout's speed (today's main).
PHYSICS_RATIO_TARGETS = {12: 2.5, 48: 2.0}
RTF_TARGET_1000, SPEED_UP_TARGET_1000 = 2.0, 1.5


def _print_targets(population: int, ours: list[dict], other: list[dict] | None) -> None:
    def verdict(met: bool) -> str:
        return "met" if met else "missed"

    if population in PHYSICS_RATIO_TARGETS:
        target = PHYSICS_RATIO_TARGETS[population]
        ratio = statistics.median(r["tick_ms"] / r["physics_ms"] for r in ours)
        print(f"{population:4d} robots: target tick / physics <= {target}: {ratio:.2f} "
              f"({verdict(ratio <= target)})", flush=True)
    if population == 1000:
        rtf = statistics.median(r["rtf"] for r in ours)
        line = (f"1000 robots: target RTF >= {RTF_TARGET_1000:g}x: {rtf:.1f}x "
                f"({verdict(rtf >= RTF_TARGET_1000)})")
        if other is not None:
            speed_up = 1 / statistics.median(
                a["tick_ms"] / b["tick_ms"] for a, b in zip(ours, other, strict=True))
            line += (f"; target speed-up >= {SPEED_UP_TARGET_1000:g}x: {speed_up:.2f}x "
                     f"({verdict(speed_up >= SPEED_UP_TARGET_1000)})")
        print(line, flush=True)


def _timer_overhead_ns(clock) -> float:
    """What the parts' wrapper measures around a call that does nothing (median of 7)."""
    def noop() -> None:
        return None

    samples = []
    for _ in range(7):
        total = 0
        for _ in range(2000):
            started = clock()
            try:
                noop()
            finally:
                total += clock() - started
        samples.append(total / 2000)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--robots", type=int, nargs="+", default=[6, 12, 24])
    parser.add_argument("--repeats", type=int, default=1, help="seeds per round (see above)")
    parser.add_argument("--layout", choices=("paper", "large"), default="paper")
    parser.add_argument("--against", type=Path, help="another checkout to alternate with")
    parser.add_argument("--parts", action="store_true", help="where this checkout's tick goes")
    parser.add_argument("--parts-runs", type=int, default=3, help="runs per part (the least)")
    args = parser.parse_args()
    runners = [Runner(ROOT)]
    if args.against is not None:
        runners.append(Runner(args.against.resolve()))
    for population in args.robots:
        specs = [runner.specs_for(population, args.repeats, args.layout) for runner in runners]
        samples: list[list[dict]] = [[] for _ in runners]
        for runner, spec in zip(runners, specs, strict=True):
            runner.measure(spec[:1], 50)  # warm-up: caches, lazy initialisation
        for k in range(args.rounds):
            # Alternate which goes first, so neither always runs right after the other.
            order = range(len(runners)) if k % 2 == 0 else reversed(range(len(runners)))
            for i in order:
                samples[i].append(runners[i].measure(specs[i], args.ticks))
        ours = samples[0]
        for runner, rounds in zip(runners, samples, strict=True):
            tick = [r["tick_ms"] for r in rounds]
            physics = statistics.median(r["physics_ms"] for r in rounds)
            ratio = statistics.median(r["tick_ms"] / r["physics_ms"] for r in rounds)
            rtf = statistics.median(r["rtf"] for r in rounds)
            print(f"{population:4d} robots: tick {statistics.median(tick):.4f} ms CPU "
                  f"(median of {args.rounds}; min {min(tick):.4f}, max {max(tick):.4f}), "
                  f"physics {physics:.4f} ms, tick / physics {ratio:.2f}, RTF {rtf:.1f}x  "
                  f"{runner.root}", flush=True)
        if len(runners) == 2:
            ratios = [a["tick_ms"] / b["tick_ms"] for a, b in zip(*samples, strict=True)]
            rtfs = [a["rtf"] / b["rtf"] for a, b in zip(*samples, strict=True)]
            print(f"{population:4d} robots: tick this / other = {statistics.median(ratios):.3f}"
                  f" (speed-up {1 / statistics.median(ratios):.2f}x), RTF this / other = "
                  f"{statistics.median(rtfs):.2f} (medians of {args.rounds} rounds)", flush=True)
        _print_targets(population, ours, samples[1] if len(runners) == 2 else None)
        if args.parts:
            per_tick, counts, ticks, tick_us = runners[0].parts(specs[0], args.ticks,
                                                                args.parts_runs)
            print(f"{population:4d} robots, where the tick goes ({ticks} ticks, least of "
                  f"{args.parts_runs} runs per part; "
                  f"us per tick, inclusive; calls per tick):")
            for label, us in per_tick.items():
                calls = f"  x{counts[label]:.1f}" if label in counts else ""
                print(f"      {label:44s} {us:8.1f}{calls}")
            print(f"      {'(the whole tick, unwrapped)':44s} {tick_us:8.1f}", flush=True)
            print(floor_line(population, per_tick), flush=True)


if __name__ == "__main__":
    main()
