"""The seeds of a sweep's trials, as the paired design needs them.

What is promised:
- every (population, arrangement, repeat) cell has its own trial seed; the algorithms of one
  cell share it and the initial placement, so two trials of a pair differ only in the
  controller (sweep.trial_seed, placement.py, analysis/paired.py; docs/tools.md "the same
  population, arrangement and run have the same seed and placement");
- a cell's seed and placement depend on the setting and the base seed, not on the rest of the
  run: the report pools runs that "simulate the same setting with the same seed (the same trial
  has the same robot seed and placement in both)" (docs/tools.md, analysis/beyond.py), the
  setting leaving out the run's size and algorithms (analysis/run.py Run.setting), so adding an
  algorithm, a population, a repeat or choosing fewer arrangements must leave the other cells
  alone; the controller's parameters too (bench/can_ablation.py, docs/algorithms.md: "the same
  seeds for every setting");
- the sensitivity configs share a base seed "so the same (population, arrangement, run) has the
  same robot seeds at every side and IR range" (docs/REPRODUCTION_SETUP.md);
- another base seed gives new trials ("Table I's trials are new ones", seed 2 against Fig. 4's 1).
"""

from __future__ import annotations

from collections import defaultdict

import pytest

from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.sweep import trial_specs

# Three populations (two arrangements at 3 robots, three elsewhere), three repeats, three
# algorithms: 8 cells x 3 repeats = 24 cells of three trials each.
BASE = ["populations=[3,4,6]", "repeats=3", "algorithms=[random_walk,can,cardinality]",
        "placement.arrangements=all", "placement.max_arrangements=3"]


def specs(*changes: str):
    return trial_specs(load_experiment(None, [*BASE, *changes]))


def cells(spec_list) -> dict[tuple[int, int, int], list]:
    by_cell = defaultdict(list)
    for s in spec_list:
        by_cell[(s.population, s.arrangement, s.repeat)].append(s)
    return dict(by_cell)


def seeds_and_placements(spec_list) -> dict[tuple[int, int, int], tuple]:
    """(seed, roster) of every cell; the cell's algorithms must agree on both."""
    out = {}
    for cell, trials in cells(spec_list).items():
        assert len({(s.seed, s.roster) for s in trials}) == 1, cell
        out[cell] = (trials[0].seed, trials[0].roster)
    return out


def test_every_cell_has_its_own_seed():
    experiment = load_experiment(None, BASE)
    cfg = experiment.config
    by_cell = cells(trial_specs(experiment))
    expected = {(p, a, r) for p in cfg.populations for a in experiment.arrangements(p)
                for r in range(cfg.repeats)}
    assert set(by_cell) == expected and len(expected) == 24  # the grid the test is about
    assert len({p for p, _, _ in expected}) == 3
    assert max(len(experiment.arrangements(p)) for p in cfg.populations) == 3
    seeds = {cell: trials[0].seed for cell, trials in by_cell.items()}
    assert len(set(seeds.values())) == len(seeds), "two cells share a trial seed"
    # And every factor on its own moves the seed (not only the combination).
    for p, a, r in expected:
        for other in ((p, a, r + 1), (p, a + 1, r), (p + 1, a, r)):
            if other in seeds:
                assert seeds[other] != seeds[(p, a, r)], (other, (p, a, r))


def test_the_algorithms_of_a_cell_share_seed_and_placement():
    experiment = load_experiment(None, BASE)
    for cell, trials in cells(trial_specs(experiment)).items():
        assert sorted(s.algorithm for s in trials) == sorted(experiment.config.algorithms), cell
        assert len({s.trial_id for s in trials}) == len(trials)
        first = trials[0]
        for other in trials[1:]:
            # A pair differs only in the controller.
            assert other.seed == first.seed, cell
            assert other.roster == first.roster, cell
            assert other.world == first.world, cell
            assert other.config_digest == first.config_digest
            assert other.controller != first.controller


@pytest.mark.parametrize("change", [
    ["algorithms=[cardinality,can,random_walk,adaptive,hoff_cardinality]"],  # added, reordered
    ["algorithms=[can]"],
    ["populations=[3,4,5,6]"],
    ["populations=[6]"],
    ["repeats=5"],
    ["placement.arrangements=[1]"],
    ["controller.freshness_window=0", "controller.corrective_max_s=0"],
    ["medium.ir_range_m=0.3"],
    ["runtime.backend=inprocess", "name=another"],
], ids=lambda c: ",".join(k.split("=")[0] for k in c))
def test_a_cells_seed_and_placement_do_not_depend_on_the_rest_of_the_run(change):
    before = seeds_and_placements(specs())
    after = seeds_and_placements(specs(*change))
    shared = set(before) & set(after)
    assert shared, "the change left no cell in common: nothing compared"
    assert {cell: after[cell] for cell in shared} == {cell: before[cell] for cell in shared}


def test_the_seeds_are_the_same_at_every_arena_side():
    """The sensitivity axes: a cell keeps its trial seed when the arena changes size (its
    placement scales with the arena, so only the seed is compared)."""
    before = {cell: seed for cell, (seed, _) in seeds_and_placements(specs()).items()}
    for side in ("1.5", "3.5"):
        after = {cell: seed for cell, (seed, _) in
                 seeds_and_placements(specs(f"arena.side_m={side}")).items()}
        shared = set(before) & set(after)
        assert len(shared) == len(before)  # the same grid of cells at either side
        assert {c: after[c] for c in shared} == {c: before[c] for c in shared}


def test_another_base_seed_gives_every_cell_a_new_seed():
    one = {cell: seed for cell, (seed, _) in seeds_and_placements(specs("seed=1")).items()}
    two = {cell: seed for cell, (seed, _) in seeds_and_placements(specs("seed=2")).items()}
    assert set(one) == set(two)
    assert not set(one.values()) & set(two.values())
