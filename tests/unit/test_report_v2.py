"""The report's analysis v2 section (docs/RULES_V2.md): per claim and run the verdict, the looks,
the pairs, the z statistic against its boundary, the repeated interval, the timeouts of each
side and the secondary RMST gain; post hoc for a run that was not a sequential study;
relaying's value against random_walk_homing; crowding beside claim (c).

The runs are written as run_experiment.py writes them (test_report.write_run; a sequential
study's run.json design and its DIR/sequential.json as the runner writes them), with paired log
ratios chosen exactly so that every verdict, look and statistic is known in advance. The
expected boundaries are computed here from the spending function with scipy, not by
stats/groupseq.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize, stats
from test_report import OVERRIDES, study_times, write_run
from test_report_crowding import CAN, CARD, add_crowding

from swarm_nav.analysis import report, sequential
from swarm_nav.analysis.claims import HOLDS, INCONCLUSIVE, NOT_HOLDS
from swarm_nav.analysis.run import POST_HOC, load
from swarm_nav.analysis.tables import load_run

LIMIT = 600.0
MAX_PAIRS, LOOKS, STEP = 40, 2, 4  # looks at 20 and 40 pairs; 4 arrangements a repeat
EQ_LOW = math.log(1 / 1.1)


def pair_times(d, repeats: int, seed: int, timeouts: dict | None = None) -> tuple[list, list]:
    """can and cardinality times of one population whose pair (arrangement a, repeat r) has
    the log ratio log(T_can / T_card) = d(a, r) exactly; timeouts[(a, r)] names the side that
    times out there (its partner then at LIMIT exp(-+d), so the restricted log ratio is d)."""
    rng = np.random.default_rng(seed)
    can, card = [], []
    for a in range(4):
        for r in range(repeats):
            x = d(a, r)
            side = (timeouts or {}).get((a, r))
            if side == "can":
                assert x > 0
                can.append(None)
                card.append(LIMIT * math.exp(-x))
            elif side == "cardinality":
                assert x < 0
                can.append(LIMIT * math.exp(x))
                card.append(None)
            else:
                t = float(rng.uniform(100.0, 300.0))
                can.append(t)
                card.append(t * math.exp(-x))
    return can, card


def sign(a: int) -> int:
    return 1 if a % 2 == 0 else -1


# 4 robots: a clear win (log ratio 0.25 +- 0.05), stopped at look 1 (20 pairs run);
# 7: equivalence (0 +- 0.3), decided at look 2; 11: undecided at 40 pairs (-0.05 +- 0.6),
# with 2 timeouts of can and 1 of cardinality among its first pairs.
def D4(a: int, r: int) -> float:
    return 0.25 + 0.05 * sign(a)


def D7(a: int, r: int) -> float:
    return 0.3 * sign(a)


def D11(a: int, r: int) -> float:
    return -0.05 + 0.6 * sign(a)


T11 = {(0, 0): "can", (1, 0): "cardinality", (2, 1): "can"}
REPEATS = {4: 5, 7: 10, 11: 10}


def sequential_times() -> dict:
    times = {}
    for n, d, timeouts in ((4, D4, None), (7, D7, None), (11, D11, T11)):
        times[("can", n)], times[("cardinality", n)] = pair_times(d, REPEATS[n], n, timeouts)
    return times


def d_values(d, n_pairs: int) -> np.ndarray:
    """The log ratios of the first n pairs in run order (repeat by repeat)."""
    return np.array([d(a, r) for r in range(10) for a in range(4)][:n_pairs])


def obf(alpha: float) -> tuple[float, float]:
    """Lan-DeMets O'Brien-Fleming boundaries of two looks at t = 1/2 and 1, one-sided."""
    a1 = 2 - 2 * stats.norm.cdf(stats.norm.ppf(1 - alpha / 2) / math.sqrt(0.5))
    c1 = stats.norm.ppf(1 - a1)
    joint = stats.multivariate_normal([0, 0], [[1, math.sqrt(0.5)], [math.sqrt(0.5), 1]])

    def excess(c2: float) -> float:  # P(Z1 < c1, Z2 >= c2) - (alpha - a1)
        return stats.norm.cdf(c1) - joint.cdf([c1, c2]) - (alpha - a1)

    return c1, optimize.brentq(excess, 0.5, 4.0, xtol=1e-10)


def z_of(d: np.ndarray, theta0: float, direction: int = 1) -> float:
    """The one-sided t statistic of theta > theta0 (direction -1: <) on the z scale."""
    t = direction * (d.mean() - theta0) / (d.std(ddof=1) / math.sqrt(d.size))
    return float(stats.norm.ppf(stats.t.cdf(t, d.size - 1)))


def design() -> dict:
    return {"rules": "v2", "max_pairs": MAX_PAIRS, "looks": LOOKS, "step": STEP,
            "look_pairs": [20, 40]}


def write_sequential(run_dir: Path, rows: list[dict] | None = None) -> None:
    """DIR/sequential.json as run_experiment.py --until-decided writes it after a look."""
    rows = load_run(run_dir) if rows is None else rows
    plan = sequential.plan(rows, LIMIT, sequential.Design(MAX_PAIRS, LOOKS, STEP), [4, 7, 11])
    (run_dir / "sequential.json").write_text(json.dumps(sequential.plan_json(plan)))


def v2_part(text: str) -> str:
    return text.split("## Analysis v2", 1)[1].split("\n## ", 1)[0]


def run_part(block: str, run_dir: Path) -> str:
    return block.split(f"### `{run_dir}`", 1)[1].split("\n### `", 1)[0]


def claim_part(block: str, key: str) -> str:
    return block.split(f"#### ({key})", 1)[1].split("\n#### ", 1)[0]


def unit_rows(block: str) -> dict[str, list[str]]:
    """The rows of a claim's table by their unit, cells stripped."""
    out = {}
    lines = block.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| unit |"))
    header = [c.strip() for c in lines[start].split("|")[1:-1]]
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        cells = [c.strip() for c in line.split("|")[1:-1]]
        out[cells[0]] = dict(zip(header, cells, strict=True))
    return out


@pytest.fixture(scope="module")
def seq(tmp_path_factory) -> tuple[Path, str]:
    root = tmp_path_factory.mktemp("v2")
    run_dir = write_run(root / "seq", OVERRIDES, sequential_times(), repeats=REPEATS,
                        run_json={"sequential": design()})
    add_crowding(run_dir, {"can": CAN, "cardinality": CARD})
    write_sequential(run_dir)
    out = report.write_report([run_dir], root / "R.md")["report"]
    return run_dir, v2_part(out.read_text())


def seq_report_text(run_dir: Path) -> str:
    return (run_dir.parent / "R.md").read_text()


def test_a_sequential_study_shows_its_verdicts_looks_and_boundaries(seq) -> None:
    run_dir, block = seq
    part = run_part(block, run_dir)
    assert part.startswith(f" ({load(run_dir).name}): sequential study")
    assert POST_HOC not in part
    assert ("sequential: --max-pairs 40 --looks 2 (looks at 20, 40 pairs), done" in part)
    # How to regenerate it: the study's own command, its design included.
    command = next(line for line in seq_report_text(run_dir).splitlines()
                   if line.startswith("python run_experiment.py") and f"--out {run_dir} " in line)
    assert command.endswith(" --until-decided --max-pairs 40 --looks 2 --jobs 2"), command
    # 20 + 40 + 40 pairs, against 3 x 40 at max-pairs everywhere
    assert "Pairs spent: 100 of 120; 17 % saved" in part
    c1_dir = obf(0.025)[0]
    c1_eq, c2_eq = obf(0.05)

    # (b) at 4 robots: a clear win, decided at the first look on its 20 pairs.
    b = claim_part(part, "b")
    assert b.startswith(f" below 6 robots: **{HOLDS}**")
    row = unit_rows(b)["4"]
    d4 = d_values(D4, 20)
    assert (row["pairs of the verdict (run)"], row["looks"], row["verdict"],
            row["decided at look"]) == ("20 (20)", "1 of 2", HOLDS, "1")
    assert row["cardinality faster (gain > 0): z / boundary"] == (
        f"**{z_of(d4, 0.0):.2f} / {c1_dir:.2f}**")
    assert row["gain below 4.8 %: z / boundary"] == (
        f"{z_of(d4, -math.log(0.952), -1):.2f} / {c1_dir:.2f}")
    # the repeated interval at look 1: the Student quantile with the upper tail of c1
    half = stats.t.ppf(stats.norm.cdf(c1_dir), 19) * d4.std(ddof=1) / math.sqrt(20)
    gains = [100 * (1 - math.exp(-x)) for x in (d4.mean(), d4.mean() - half, d4.mean() + half)]
    assert row["gain [repeated 95 % interval]"] == (
        f"{gains[0]:.1f} % [{gains[1]:.1f}, {gains[2]:.1f}]")
    assert row["against 4.8 %"] == "above" and row["timeouts can / cardinality"] == "0 / 0"
    # the secondary: the relative gain of the restricted means over the same pairs
    can, card = (np.array(x) for x in pair_times(D4, 5, 4))
    assert row["RMST gain [95 %] (secondary)"].startswith(
        f"{100 * (can.mean() - card.mean()) / can.mean():.1f} % [")

    # (a) at 7 robots: equivalence, not yet shown at look 1, shown at look 2.
    a = claim_part(part, "a")
    assert a.startswith(f" 6 to 9 robots: **{HOLDS}**") and "the last unit at look 2" in a
    row = unit_rows(a)["7"]
    d7 = d_values(D7, 40)
    assert (row["pairs of the verdict (run)"], row["looks"], row["decided at look"]) == (
        "40 (40)", "2 of 2", "2")
    assert z_of(d_values(D7, 20), EQ_LOW) < c1_eq  # why look 1 did not decide it
    assert row["equivalent within +-10 %: z / boundary"] == (
        f"**{z_of(d7, EQ_LOW):.2f} / {c2_eq:.2f}**")
    assert "gain [repeated 90 % interval]" in row

    # (c) at 11 robots and its pool: undecided at max-pairs, inconclusive, timeouts shown.
    c = claim_part(part, "c")
    assert c.startswith(f" above 9 robots (pooled 10-12): **{INCONCLUSIVE}**")
    assert "Not decided: 1 of 1 units undecided" in c
    rows = unit_rows(c)
    d11 = d_values(D11, 40)
    for unit in ("11", "pooled 10-12 (the claim's verdict)"):
        row = rows[unit]
        assert (row["verdict"], row["decided at look"], row["looks"]) == (
            INCONCLUSIVE, "-", "2 of 2")
        assert row["timeouts can / cardinality"] == "2 / 1"
    # two units (11 and the pool) in each of (c)'s Holm families: the first at alpha / 2
    z = z_of(d11, 0.0, -1)
    assert z < 1.0 and rows["11"]["cardinality slower (gain < 0): z / boundary"] == (
        f"{z:.2f} / {obf(0.025 / 2)[1]:.2f}")
    assert rows["pooled 10-12 (the claim's verdict)"]["RMST gain [95 %] (secondary)"] == "-"


def test_the_summary_line(seq) -> None:
    run_dir, block = seq
    line = next(x for x in block.splitlines() if x.startswith(f"| `{run_dir}`"))
    assert [c.strip() for c in line.split("|")[3:-1]] == [
        "100 of 120; 17 % saved", f"**{HOLDS}**", f"**{HOLDS}**", f"**{INCONCLUSIVE}**"]


def test_crowding_beside_claim_c(seq) -> None:
    run_dir, block = seq
    c = claim_part(run_part(block, run_dir), "c")
    crowd = [x for x in c.split("Crowding at these populations", 1)[1].splitlines()
             if x.startswith("| can") or x.startswith("| cardinality")]
    assert [x.split("|")[2].strip() for x in crowd] == ["11", "11"]  # only (c)'s populations
    assert "Crowding at these populations" not in claim_part(run_part(block, run_dir), "b")


def test_sequential_json_checked_against_the_replay(tmp_path) -> None:
    times = sequential_times()
    run_dir = write_run(tmp_path / "seq", OVERRIDES, times, repeats=REPEATS,
                        run_json={"sequential": design()})
    rows = load_run(run_dir)
    write_sequential(run_dir, [r for r in rows if r["repeat"] < 5])  # the plan at look 1
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    part = run_part(v2_part(out.read_text()), run_dir)
    assert "differs from this replay" in part and "the verdicts here are the replay's" in part
    write_sequential(run_dir)
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    assert "DIR/sequential.json, the runner's last plan, is this replay" in out.read_text()
    (run_dir / "sequential.json").unlink()  # the design in run.json is enough
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    part = run_part(v2_part(out.read_text()), run_dir)
    assert "sequential study" in part and "no DIR/sequential.json" in part


def test_a_study_still_running_says_what_it_needs(tmp_path) -> None:
    times = {k: v[:20] for k, v in sequential_times().items()}  # every population at look 1
    repeats = {4: 5, 7: 5, 11: 5}
    run_dir = write_run(tmp_path / "seq", OVERRIDES, times, repeats=repeats,
                        run_json={"sequential": design()})
    write_sequential(run_dir)
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    part = run_part(v2_part(out.read_text()), run_dir)
    assert "still running" in part
    assert "Still running: 7 (+20 pairs to its next look), 11 (+20 pairs to its next look)" in part
    # 60 pairs spent of 120; nothing is saved while the study runs
    assert "Pairs spent: 60 of 120 so far against" in part and "saved" not in part


def scaled(factor_low: float, factor_high: float, seed: int) -> dict:
    """can from study_times; cardinality = can x uniform(low, high) at every population."""
    rng = np.random.default_rng(seed)
    base = study_times()
    return {k: (v if k[0] == "can" else
                [t * rng.uniform(factor_low, factor_high) for t in base[("can", k[1])]])
            for k, v in base.items()}


@pytest.mark.parametrize(("times", "verdicts"), [
    # cardinality 20-25 % faster at 4, the same at 7, 20-30 % slower at 11 (study_times)
    (study_times(), {"a": HOLDS, "b": HOLDS, "c": HOLDS}),
    # cardinality 20 % slower everywhere: (a) outside +-10 %, (b) below 4.8 %; (c) slower
    (scaled(1.19, 1.21, 1), {"a": NOT_HOLDS, "b": NOT_HOLDS, "c": HOLDS}),
    # 2 % faster with a tight spread: better, and shown below 4.8 %; (c) at most 10 % slower
    (scaled(0.975, 0.985, 2), {"a": HOLDS, "b": HOLDS, "c": NOT_HOLDS}),
])
def test_a_run_without_a_design_is_judged_post_hoc(tmp_path, times, verdicts) -> None:
    run_dir = write_run(tmp_path / "old", OVERRIDES, times)
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    block = v2_part(out.read_text())
    part = run_part(block, run_dir)
    assert part.startswith(f" ({load(run_dir).name}): {POST_HOC}")
    line = next(x for x in block.splitlines() if x.startswith(f"| `{run_dir}`"))
    assert [c.strip() for c in line.split("|")[2:-1]] == [
        POST_HOC, "36 (every pair it has)",
        *[f"**{verdicts[k]} (post hoc)**" for k in "abc"]]
    for key in "abc":
        claim = claim_part(part, key)
        assert f": **{verdicts[key]} (post hoc)**" in claim.splitlines()[0]
        for row in unit_rows(claim).values():
            assert row["looks"] == "1 of 1" and row["pairs of the verdict (run)"] == "12 (12)"
    if verdicts == {"a": HOLDS, "b": HOLDS, "c": NOT_HOLDS}:
        row = unit_rows(claim_part(part, "b"))["4"]
        assert row["verdict"] == f"{HOLDS}: better, by less than 4.8 %"
        assert row["against 4.8 %"] == "below"


def test_other_post_hoc_runs_are_collapsed_and_designed_runs_first(tmp_path) -> None:
    old = write_run(tmp_path / "old", OVERRIDES, study_times())
    other = write_run(tmp_path / "other", [*OVERRIDES, "arena.side_m=3.0"], study_times(3))
    seq_dir = write_run(tmp_path / "seq", OVERRIDES, sequential_times(), repeats=REPEATS,
                        run_json={"sequential": design()})
    out = report.write_report([old, other, seq_dir], tmp_path / "R.md")["report"]
    block = v2_part(out.read_text())
    # the sequential study first, then the primary (open), then the other post hoc run (shut)
    order = [block.index(f"### `{r}`") for r in (seq_dir, old, other)]
    assert order == sorted(order)
    assert f"<details><summary><code>{other}</code>: v2 {POST_HOC}</summary>" in block
    assert f"<code>{old}</code>" not in block


def relaying_times(seed: int) -> dict:
    """random_walk_homing 1.5 x can's time; cardinality = can x uniform(0.8, 1.2)."""
    rng = np.random.default_rng(seed)
    base = study_times()
    times = {}
    for n in (4, 7, 11):
        can = np.array(base[("can", n)])
        times[("can", n)] = list(can)
        times[("cardinality", n)] = list(can * rng.uniform(0.8, 1.2, can.size))
        times[("random_walk_homing", n)] = list(1.5 * can)
    return times


def test_relaying_value_against_random_walk_homing(tmp_path) -> None:
    times = relaying_times(7)
    run_dir = write_run(tmp_path / "relay",
                        [*OVERRIDES[:2], "algorithms=[random_walk_homing,can,cardinality]"],
                        times)
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    part = run_part(v2_part(out.read_text()), run_dir)
    relay = part.split("#### Relaying's value: can and cardinality against "
                       "random_walk_homing", 1)[1]
    lines = [x for x in relay.splitlines() if x.startswith("| ") and x[2].isdigit()]
    assert [x.split("|")[1].strip() for x in lines] == ["4", "7", "11"]
    for line in lines:
        n = int(line.split("|")[1])
        cells = [c.strip() for c in line.split("|")[1:-1]]
        assert cells[1] == "100 % / 100 % / 100 %"
        # can: every pair at 1 / 1.5 of the floor's time, a gain of 1/3 on both scales
        assert cells[2:5] == ["12", "33.3 % [33.3, 33.3]", "33.3 % [33.3, 33.3]"]
        d = np.log(np.array(times[("random_walk_homing", n)])
                   / np.array(times[("cardinality", n)]))
        half = stats.t.ppf(0.975, 11) * d.std(ddof=1) / math.sqrt(12)
        g = [100 * (1 - math.exp(-x)) for x in (d.mean(), d.mean() - half, d.mean() + half)]
        assert cells[5:7] == ["12", f"{g[0]:.1f} % [{g[1]:.1f}, {g[2]:.1f}]"]
    # no floor in the run: no relaying table
    plain = write_run(tmp_path / "plain", OVERRIDES, study_times())
    text = report.write_report([plain], tmp_path / "P.md")["report"].read_text()
    assert "Relaying's value" not in text and "## Analysis v2" in text


def test_no_v2_section_without_can_and_cardinality(tmp_path) -> None:
    run = write_run(tmp_path / "rw", ["populations=[4]", "algorithms=[random_walk]"],
                    {("random_walk", 4): [50.0, None, 70.0]})
    text = report.write_report([run], tmp_path / "R.md")["report"].read_text()
    assert "Analysis v2" not in text


def test_the_secondary_is_on_the_verdicts_pairs(tmp_path) -> None:
    # 4 robots ran on to 40 pairs (as a pool member does while the pool is open) but was
    # decided at look 1: its verdict, timeouts and RMST gain are those of the first 20 pairs
    def later_equal(a: int, r: int) -> float:  # the pairs after look 1: no gain at all
        return D4(a, r) if r < 5 else 0.0

    times = sequential_times()
    times[("can", 4)], times[("cardinality", 4)] = pair_times(later_equal, 10, 4)
    run_dir = write_run(tmp_path / "seq", OVERRIDES, times, repeats={4: 10, 7: 10, 11: 10},
                        run_json={"sequential": design()})
    out = report.write_report([run_dir], tmp_path / "R.md")["report"]
    row = unit_rows(claim_part(run_part(v2_part(out.read_text()), run_dir), "b"))["4"]
    assert (row["pairs of the verdict (run)"], row["decided at look"]) == ("20 (40)", "1")
    can, card = (np.array(x).reshape(4, 10)[:, :5] for x in times_of_4(times))
    first = 100 * (can.mean() - card.mean()) / can.mean()
    every = np.array(times_of_4(times))
    assert abs(first - 100 * (every[0].mean() - every[1].mean()) / every[0].mean()) > 5
    assert row["RMST gain [95 %] (secondary)"].startswith(f"{first:.1f} % [")


def times_of_4(times: dict) -> tuple[list, list]:
    return times[("can", 4)], times[("cardinality", 4)]


def test_parameter_cells_are_shown_beside_the_base_runs_first_pairs(tmp_path) -> None:
    """A one-look study whose config is a sequential run's with a controller parameter changed
    is a sensitivity cell of that run: the report puts it beside the base run's first pairs
    judged the same way (one look at the cell's pair count) and names the claims whose verdict
    moved. A one-look run that also changes the arena is no cell of it."""
    base = write_run(tmp_path / "base", OVERRIDES, sequential_times(), repeats=REPEATS,
                     run_json={"sequential": design()})
    write_sequential(base)
    cell_design = {"rules": "v2", "max_pairs": 20, "looks": 1, "step": STEP, "look_pairs": [20]}

    def no_effect(a: int, r: int) -> float:
        return 0.3 * sign(a)

    times = {}
    for n, d in ((4, no_effect), (7, D7), (11, D11)):
        times[("can", n)], times[("cardinality", n)] = pair_times(d, 5, n)
    cells = []
    for name, extra in (("cell", ["controller.freshness_window=5"]),
                        ("other", ["controller.freshness_window=5", "arena.side_m=2.5"])):
        run_dir = write_run(tmp_path / name, OVERRIDES + extra, times, repeats=5,
                            run_json={"sequential": cell_design})
        plan = sequential.plan(load_run(run_dir), LIMIT, sequential.Design(20, 1, STEP),
                               [4, 7, 11])
        (run_dir / "sequential.json").write_text(json.dumps(sequential.plan_json(plan)))
        cells.append(run_dir)
    text = report.write_report([base, *cells], tmp_path / "R.md")["report"].read_text()
    part = text.split("## Analysis v2: sensitivity of the algorithms' own parameters", 1)[1]
    part = part.split("\n## ", 1)[0]
    assert f"### Parameters of the algorithms, against `{base}`" in part
    assert f"`{cells[1]}`" not in part and "side_m" not in part
    default = f"the default: `{base}`'s first 20 pairs"
    b = part.split("(b) below 6 robots:", 1)[1].split("\n(c)", 1)[0]
    b_rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
              for line in b.splitlines() if line.startswith("| ") and "---" not in line}
    # the base's first 20 pairs at 4 robots: a clear win at one look; the cell: no effect
    d4 = d_values(D4, 20)
    assert b_rows[default][0] == f"**{HOLDS}**"
    assert b_rows[default][1].startswith(f"**{100 * (1 - math.exp(-d4.mean())):.1f} % [")
    assert b_rows["freshness_window 10 -> 5"][0] == f"**{INCONCLUSIVE}**"
    assert b_rows["freshness_window 10 -> 5"][1].startswith("0.0 % [")
    assert ("A claim's verdict that differs from the default row's: (b) with "
            f"freshness_window 10 -> 5: {INCONCLUSIVE}") in part
    assert list(b_rows) == ["cell", default, "freshness_window 10 -> 5"]
