"""The paper's claims by v2's pre-registered sequential rules (analysis/claims_v2.py,
docs/RULES_V2.md): per run how v2 was applied and the pairs it spent, per claim a row per unit
(the looks, each hypothesis's z against its boundary, the repeated interval, the timeouts, the
secondary RMST gain), the crowding beside claim (c), and relaying's value where a run has
random_walk_homing. A run that was not a sequential study is judged post hoc, and labelled so."""

from __future__ import annotations

import math
from collections.abc import Sequence

from swarm_nav.analysis import claims_v2
from swarm_nav.analysis.claims import BASELINE, CANDIDATE
from swarm_nav.analysis.markdown import fmt_percent, fmt_rate, md_table
from swarm_nav.analysis.run import (
    NO_RELAYING,
    POST_HOC,
    RelayingCell,
    Run,
    RunV2,
    config_difference,
)
from swarm_nav.analysis.sections.crowding import crowding_table
from swarm_nav.analysis.sections.v1 import claim_heading

# What a unit's two rejected hypotheses say of (b) and (c)
QUALIFIER = {"b": f"better, by less than {100 * claims_v2.PAPER_GAIN:g} %",
             "c": f"slower, by less than {100 * claims_v2.EQUIVALENCE_MARGIN:g} %"}


def _z_cell(z: float | None, boundary: float | None) -> str:
    """A hypothesis's z statistic against its boundary at the look; bold when it crossed."""
    if z is None or boundary is None or not math.isfinite(z):
        return "-"
    text = f"{z:.2f} / {boundary:.2f}"
    return f"**{text}**" if z >= boundary else text


def _gain(gain: tuple[float, float, float] | None) -> str:
    if gain is None:
        return "-"
    return f"{100 * gain[0]:.1f} % [{100 * gain[1]:.1f}, {100 * gain[2]:.1f}]"


def _unit_name(unit: int | str) -> str:
    return f"{unit} (the claim's verdict)" if unit == claims_v2.POOL else str(unit)


def _v2_verdict(verdict: str, v2: RunV2) -> str:
    return f"{verdict} (post hoc)" if v2.post_hoc else verdict


def _design_text(v2: RunV2) -> str:
    if v2.design is None:
        return POST_HOC
    d = v2.design
    looks = ", ".join(str(n) for n in d.sizes)
    state = "done" if v2.plan is not None and v2.plan.done else "still running"
    return (f"sequential: --max-pairs {d.max_pairs} --looks {d.looks} (looks at {looks} "
            f"pairs), {state}")


def _spent_text(v2: RunV2) -> str:
    fixed = v2.fixed_pairs()
    spent = v2.pairs_spent()
    if fixed is None:
        return f"{spent} (every pair it has)"
    if v2.plan is not None and not v2.plan.done:  # nothing is saved before the study ends
        return f"{spent} of {fixed} so far"
    saved = f"; {100 * (fixed - spent) / fixed:.0f} % saved" if fixed else ""
    return f"{spent} of {fixed}{saved}"


def v2_summary(runs: Sequence[Run]) -> str:
    rows = []
    for run in runs:
        v2 = run.v2
        if v2 is None:
            continue
        rows.append([f"`{run.path}`", _design_text(v2), _spent_text(v2)]
                    + [f"**{_v2_verdict(r.verdict, v2)}**" for r in v2.claims])
    return md_table(["run", "v2 applied", "pairs spent (of max-pairs in every population)"]
                  + [f"({c.key}) {c.range_text}" for c in claims_v2.CLAIMS_V2], rows)


def _claim_state(result, v2: RunV2) -> str:
    counted = [u for u in result.units if u.verdict != claims_v2.NOT_FEASIBLE]
    if result.claim.key == "c":
        counted = [u for u in counted if u.unit == claims_v2.POOL] or counted
    open_units = [u for u in counted if u.decided_at is None]
    spent = sum(v2.unit_pairs_run(u.unit) for u in result.units if u.unit != claims_v2.POOL)
    if not counted:
        state = "No feasible unit"
    elif open_units:
        state = f"Not decided: {len(open_units)} of {len(counted)} units undecided"
    else:
        state = f"Decided, the last unit at look {max(u.decided_at for u in counted)}"
    return f"{state}; {spent} pair{'' if spent == 1 else 's'} spent over its populations"


def v2_claim_table(result, v2: RunV2) -> str:
    key = result.claim.key
    first = claims_v2.hypotheses_of(key, 0)
    level = "90 %" if key == "a" else "95 %"
    k = len(v2.design.sizes) if v2.design is not None else 1
    header = ["unit", "pairs of the verdict (run)", "looks", "verdict", "decided at look",
              f"{first[0].name}: z / boundary", f"{first[1].name}: z / boundary",
              f"gain [repeated {level} interval]"]
    if key == "b":
        header.append("against 4.8 %")
    header += [f"timeouts {BASELINE} / {CANDIDATE}", "RMST gain [95 %] (secondary)"]
    rows = []
    for u in result.units:
        names = [h.name for h in claims_v2.hypotheses_of(key, u.unit)]
        verdict = u.verdict
        if len(u.rejected) == 2 and key in QUALIFIER:
            verdict += f": {QUALIFIER[key]}"
        st = u.stats
        secondary = v2.secondary.get((key, u.unit))
        row = [_unit_name(u.unit), f"{st.n} ({v2.unit_pairs_run(u.unit)})",
               f"{u.looks} of {k}", verdict, "-" if u.decided_at is None else u.decided_at,
               *[_z_cell(u.z.get(n), u.boundary.get(n)) for n in names], _gain(u.gain)]
        if key == "b":
            row.append(u.paper_gain or "-")
        row += [f"{st.timeouts_baseline} / {st.timeouts_candidate}",
                "-" if secondary is None else fmt_percent(secondary)]
        rows.append(row)
    return md_table(header, rows)


def v2_run_section(run: Run, heading: str = "###") -> str:
    v2 = run.v2
    label = "sequential study" if not v2.post_hoc else POST_HOC
    parts = [f"{heading} `{run.path}` ({run.name}): {label}\n"]
    if v2.post_hoc:
        parts.append("Not run as a sequential study: judged with one look at all its pairs "
                     "(information fraction 1, the fixed-sample tests), after the fact. Every "
                     "verdict below is post hoc.\n")
    else:
        plan = v2.plan
        running = [p for p in plan.populations if p.running]
        agrees = v2.saved_agrees()
        saved = ("no DIR/sequential.json (the study stopped before its first look)"
                 if agrees is None else
                 "DIR/sequential.json, the runner's last plan, is this replay" if agrees else
                 "DIR/sequential.json, the runner's last plan, differs from this replay (trials "
                 "ran after its last look, e.g. an interrupted batch): the verdicts here are "
                 "the replay's")
        parts.append(f"{_design_text(v2)}. Verdicts replayed from the trials on the design's "
                     f"looks; {saved}. Pairs spent: {_spent_text(v2)} against running "
                     f"--max-pairs {v2.design.max_pairs} in each of its "
                     f"{len(plan.populations)} populations."
                     + ("" if not running else " Still running: " + ", ".join(
                         f"{p.population} (+{p.to_add} pairs to its next look)"
                         for p in running) + ".") + "\n")
    for result in v2.claims:
        claim = result.claim
        parts += claim_heading(f"{heading}#", claim, _v2_verdict(result.verdict, v2),
                               f"Rule: {claim.rule_text}. {_claim_state(result, v2)}.",
                               bool(result.units))
        if not result.units:
            continue
        parts.append(v2_claim_table(result, v2))
        if claim.key == "c":
            crowd = crowding_table([r for r in run.rows if claim.populations(r["population"])])
            parts.append("Crowding at these populations, beside claim (c): what its congestion "
                         "is made of (counts per minute of sim time and D's shares, as in the "
                         "report's crowding tables):\n\n" + crowd if crowd
                         else "This run's trials did not measure crowding.\n")
    relay = run.relaying
    if relay:
        parts.append(f"{heading}# Relaying's value: {BASELINE} and {CANDIDATE} against "
                     f"{NO_RELAYING}\n\n" + relaying_text() + relaying_table(relay))
    return "\n".join(parts)


def relaying_text() -> str:
    return (f"`{NO_RELAYING}` steers to T only while it hears T itself and uses nothing "
            f"relayed (the no-relaying floor), so the gain of an algorithm over it is what "
            f"relaying is worth there. Paired on the same trials (population, arrangement, run), "
            f"a timeout at the limit. gain = 1 - exp(-mean log(T_{NO_RELAYING} / T_algorithm)) "
            f"with a 95 % t interval (v2's effect scale; descriptive, no verdict, no "
            f"correction), and the relative gain of the restricted means with its BCa "
            f"bootstrap 95 % interval. Positive: the relaying algorithm reaches T sooner.\n\n")


def relaying_table(cells: Sequence[RelayingCell]) -> str:
    by = {(c.population, c.algorithm): c for c in cells}
    header = ["robots", f"success {NO_RELAYING} / {BASELINE} / {CANDIDATE}"]
    for algorithm in (BASELINE, CANDIDATE):
        header += [f"{algorithm}: pairs", f"{algorithm}: gain [95 %]",
                   f"{algorithm}: RMST gain [95 %]"]
    rows = []
    for n in sorted({c.population for c in cells}):
        mine = [by.get((n, a)) for a in (BASELINE, CANDIDATE)]
        floor = next(c.floor_success for c in mine if c is not None)
        row = [n, " / ".join([fmt_rate(floor),
                              *[fmt_rate(c.success if c else None) for c in mine]])]
        for c in mine:
            row += (["-", "-", "-"] if c is None
                    else [c.pairs, fmt_percent(c.gain), fmt_percent(c.rmst_gain)])
        rows.append(row)
    return md_table(header, rows)


def v2_section(runs: Sequence[Run], primary: Run | None) -> str:
    """Analysis v2 of every run that compares can with cardinality ("" when none does)."""
    judged = [r for r in runs if r.v2 is not None]
    if not judged:
        return ""
    ordered = [r for r in judged if not r.v2.post_hoc] + [r for r in judged if r.v2.post_hoc]
    parts = [
        "The second rule set, pre-registered in docs/RULES_V2.md (swarm_nav/analysis/"
        "claims_v2.py) before any result it judges; v1 above stays as it was. The effect is "
        f"theta, the mean over the pairs of log(T_{BASELINE} / T_{CANDIDATE}), every time "
        f"restricted at the limit (a timeout enters at the limit, never dropped), shown as the "
        f"gain 1 - exp(-theta) (positive: {CANDIDATE} faster). A unit (a population, and for "
        "(c) the pool of 10-12, whose verdict is the claim's) has two one-sided hypotheses, "
        "one whose rejection says the claim holds there and one that says it does not; each "
        "is tested by its t statistic on the z scale against a Lan-DeMets O'Brien-Fleming "
        "boundary at its level under Holm's step-down across the claim's units (z / boundary "
        "below, bold where it crossed). A unit is decided at the first look that rejects "
        "one; the interval is the repeated one at that look. The timeouts of each side are "
        "those of the verdict's pairs; the RMST gain is secondary and decides nothing.\n",
        "A run made by `run_experiment.py --until-decided` is judged on the looks of its "
        "design. Any other run is judged with one look at all its pairs: the rules were "
        f"written for the decisive study, so such verdicts are labelled **{POST_HOC}**.\n",
        v2_summary(ordered)]
    for run in ordered:
        body = v2_run_section(run)
        if run.v2.post_hoc and run is not primary:
            body = (f"<details><summary><code>{run.path}</code>: v2 {POST_HOC}</summary>\n\n"
                    + body + "</details>\n")
        parts.append(body)
    return "\n".join(parts)



# What a parameter-sensitivity cell may differ from its base run in besides the controller's
# parameters: its name, its algorithms (v2 reads can and cardinality only) and how it ran.
_CELL_FREE_KEYS = ("name", "algorithms", "repeats")
_CELL_FREE_PREFIXES = ("runtime.",)


def _config_difference(run: Run, base: Run) -> dict[str, tuple]:
    return config_difference(run.flat, base.flat, _CELL_FREE_KEYS, _CELL_FREE_PREFIXES)


def sensitivity_cells(runs: Sequence[Run]) -> list[tuple[Run, list[tuple[Run, dict]]]]:
    """The parameter-sensitivity cells among `runs`: a sequential run of one look whose config
    is a multi-look sequential run's (its base) with controller parameters changed and nothing
    else of the setting (docs/DECISIVE_STUDY.md #4). Per base run, its cells with what they
    change ({key: (base's value, the cell's)})."""
    def sequential(run: Run, looks) -> bool:
        v2 = run.v2
        return v2 is not None and v2.design is not None and looks(len(v2.design.sizes))

    bases = [r for r in runs if sequential(r, lambda k: k > 1)]
    found: dict[int, list[tuple[Run, dict]]] = {}
    for run in runs:
        if not sequential(run, lambda k: k == 1):
            continue
        for base in bases:
            diff = _config_difference(run, base)
            if diff and all(k.startswith("controller.") for k in diff):
                found.setdefault(id(base), []).append((run, diff))
                break
    return [(base, found[id(base)]) for base in bases if id(base) in found]


def _cell_name(diff: dict) -> str:
    return ", ".join(f"{k.removeprefix('controller.')} {theirs!r} -> {mine!r}"
                     for k, (theirs, mine) in diff.items())


def _cell_gain(u) -> str:
    text = _gain(u.gain)
    return f"**{text}** ({u.verdict})" if u.decided_at is not None else text


def v2_sensitivity_section(runs: Sequence[Run]) -> str:
    """Each parameter-sensitivity cell beside its base run's first pairs judged the same way
    (one look at the cell's pair count): whether a verdict of the base hangs on a parameter.
    "" when `runs` hold no such cell."""
    parts = []
    for base, cells in sensitivity_cells(runs):
        n = cells[0][0].v2.design.sizes[0]
        default = claims_v2.evaluate_v2(base.rows, base.limit_s, looks=[n])
        rows_by_claim: dict[str, list] = {c.key: [] for c in claims_v2.CLAIMS_V2}
        units_by_claim: dict[str, list] = {}
        entries = [(f"the default: `{base.path}`'s first {n} pairs", default)]
        entries += [(_cell_name(diff), cell.v2.claims) for cell, diff in cells]
        for label, claims in entries:
            for result in claims:
                units = [u.unit for u in result.units]
                units_by_claim.setdefault(result.claim.key, units)
                by_unit = {u.unit: u for u in result.units}
                rows_by_claim[result.claim.key].append(
                    [label, f"**{result.verdict}**"]
                    + [_cell_gain(by_unit[u]) if u in by_unit else "-"
                       for u in units_by_claim[result.claim.key]])
        default_verdicts = {r.claim.key: r.verdict for r in default}
        moved = [f"({r.claim.key}) with {_cell_name(diff)}: {r.verdict}"
                 for cell, diff in cells for r in cell.v2.claims
                 if r.verdict != default_verdicts.get(r.claim.key)]
        parts.append(
            f"### Parameters of the algorithms, against `{base.path}`\n\n"
            f"Each cell is `{base.path}`'s config with one of the algorithms' own parameters "
            f"changed, on the same seed, so its (population, arrangement, repeat) trials have "
            f"the base run's placements and robot seeds; it runs {n} pairs a population and is "
            f"judged with one look there (a fixed-sample v2 evaluation, designed as such). The "
            f"default row is the base run's first {n} pairs of each population judged the same "
            f"way. Gains in % with the interval at that look; bold where a unit was decided. "
            + ("A claim's verdict that differs from the default row's: "
               + "; ".join(moved) + "." if moved
               else "No claim's verdict differs from the default row's.") + "\n")
        for claim in claims_v2.CLAIMS_V2:
            units = units_by_claim.get(claim.key)
            if not units:
                continue
            parts.append(f"({claim.key}) {claim.range_text}:\n\n" + md_table(
                ["cell", "verdict", *[_unit_name(u) for u in units]],
                rows_by_claim[claim.key]))
    return "\n".join(parts)
