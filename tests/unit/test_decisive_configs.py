"""The decisive study's configs (config/decisive/, docs/DECISIVE_STUDY.md) are pre-registered:
every one loads through the project's loader and has the design facts issue 25 names (arena
side, IR range, populations, algorithms, medium preset, seed, and the sequential design of the
command the study doc pins), the adaptive config's thresholds and window are its derivation
from the geometry, every pinned command passes `run_experiment.py --check` (exit 0, nothing
written) and a bad key in a copy exits 2. An edit that breaks the pre-registration fails here;
a new design is a new, named config (and a new row below)."""

from __future__ import annotations

import hashlib
import math
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import runexp

from swarm_nav.core.params import ControllerParams
from swarm_nav.experiment.config import load_experiment

REPO = Path(__file__).resolve().parents[2]
DECISIVE = REPO / "config" / "decisive"
DOC = REPO / "docs" / "DECISIVE_STUDY.md"
PAPER = tuple(range(3, 13))
FIVE = frozenset({"can", "cardinality", "random_walk_homing", "hoff_cardinality", "adaptive"})
PAIR = frozenset({"can", "cardinality"})
SEED = 25  # the decisive study's seed: no v1 run used it (1, 2, 3)


@dataclass(frozen=True)
class Facts:
    side_m: float
    populations: tuple[int, ...]
    algorithms: frozenset[str]
    max_pairs: int | None  # the sequential design of the pinned command (None: not the runner)
    looks: int | None
    preset: str = "none"
    controller: dict = field(default_factory=dict)  # the keys set off their defaults
    repeats: int | None = None  # only where the repeats are the design (the bench)


SENSITIVITY = {  # file stem -> (controller key, value)
    "freshness_window_5": ("freshness_window", 5),
    "freshness_window_20": ("freshness_window", 20),
    "corrective_max_2": ("corrective_max_s", 2.0),
    "corrective_max_8": ("corrective_max_s", 8.0),
    "walk_mean_run_2.5": ("walk_mean_run_s", 2.5),
    "walk_mean_run_10": ("walk_mean_run_s", 10.0),
    "cruise_speed_0.075": ("cruise_speed_mps", 0.075),
    "cruise_speed_0.125": ("cruise_speed_mps", 0.125),
}
DERIVED_ADAPTIVE = {"adaptive_sparse_below": 0.27, "adaptive_dense_above": 0.48,
                    "adaptive_window_s": 20.0, "adaptive_dwell_s": 10.0}
EXPECTED: dict[str, Facts] = {
    "paper_2.53.yaml": Facts(2.53, PAPER, FIVE, 300, 5),
    "epuck_irrb_2.53.yaml": Facts(2.53, PAPER, FIVE, 300, 5, preset="epuck_irrb"),
    "crowded_1.50.yaml": Facts(1.5, tuple(range(10, 17)), PAIR, 300, 5),
    "adaptive_2.53.yaml": Facts(2.53, PAPER, PAIR | {"adaptive"}, 300, 5,
                                controller=DERIVED_ADAPTIVE),
    "can_ablation_2.53.yaml": Facts(2.53, (4, 6, 9, 12), PAIR, None, None, repeats=8),
    **{f"sensitivity/{stem}.yaml": Facts(2.53, PAPER, PAIR, 20, 1, controller={key: value})
       for stem, (key, value) in SENSITIVITY.items()},
}


def rel(name: str) -> str:
    return f"config/decisive/{name}"


def test_every_config_under_config_decisive_is_in_the_table() -> None:
    found = sorted(str(p.relative_to(DECISIVE)) for p in DECISIVE.rglob("*") if p.is_file())
    assert found == sorted(EXPECTED), "a config added or removed: it needs its row here"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_the_config_loads_with_its_design_facts(name: str) -> None:
    facts = EXPECTED[name]
    cfg = load_experiment(DECISIVE / name).config
    assert cfg.arena.side_m == facts.side_m
    assert cfg.medium.ir_range_m == 0.40  # the paper's 40 cm, in every setting
    assert tuple(cfg.populations) == facts.populations
    assert frozenset(cfg.algorithms) == facts.algorithms
    assert len(cfg.algorithms) == len(facts.algorithms)
    assert cfg.medium.preset == facts.preset
    assert cfg.seed == SEED
    assert cfg.timing.time_limit_s == 600.0 and cfg.timing.control_period_s == 0.1
    assert (cfg.placement.mode, cfg.placement.max_arrangements,
            cfg.placement.arrangements) == ("lattice", 4, "all")
    assert cfg.runtime.backend == "inprocess" and cfg.runtime.record is False
    if facts.repeats is not None:
        assert cfg.repeats == facts.repeats
    defaults = ControllerParams()
    off_default = {k: v for k, v in cfg.controller.model_dump().items()
                   if k != "algorithm" and v != getattr(defaults, k)}
    assert off_default == facts.controller
    # every other key of the world is the primary run's (a sensitivity cell, the noisy medium,
    # the derived adaptive and the ablation differ from it only where they say)
    if facts.side_m == 2.53:
        primary = load_experiment(DECISIVE / "paper_2.53.yaml").resolved
        mine = load_experiment(DECISIVE / name).resolved
        for section in ("arena", "robot", "proximity", "timing", "placement"):
            assert mine[section] == primary[section], section
        assert {k: v for k, v in mine["medium"].items() if k != "preset"} == {
            k: v for k, v in primary["medium"].items() if k != "preset"}


def test_sensitivity_brackets_each_parameter_around_its_default() -> None:
    defaults = ControllerParams()
    values: dict[str, list] = {}
    for key, value in SENSITIVITY.values():
        values.setdefault(key, []).append(value)
    assert sorted(values) == sorted(
        ["freshness_window", "corrective_max_s", "walk_mean_run_s", "cruise_speed_mps"])
    for key, pair in values.items():
        low, high = sorted(pair)
        assert low < getattr(defaults, key) < high, key


def shortest_trial_s(cfg) -> float:
    """The shortest trial the geometry allows: D and T in opposite corners, D driving straight
    at the cruise speed until it touches T."""
    span = cfg.arena.side_m - 2 * cfg.placement.corner_margin_m
    touch = 2 * cfg.robot.radius_m + cfg.timing.touch_margin_m
    return (math.sqrt(2) * span - touch) / cfg.controller.cruise_speed_mps


def test_the_derived_adaptive_is_its_derivation() -> None:
    cfg = load_experiment(DECISIVE / "adaptive_2.53.yaml").config
    rho = cfg.medium.ir_range_m / cfg.arena.side_m
    p = math.pi * rho ** 2 - 8 / 3 * rho ** 3 + rho ** 4 / 2
    c = cfg.controller
    assert c.adaptive_sparse_below == round((6 - 2) * p, 2)  # 0.273 at 6 robots
    assert c.adaptive_dense_above == round((9 - 2) * p, 2)  # 0.478 at 9
    shortest = shortest_trial_s(cfg)
    assert shortest == pytest.approx(30.7, abs=0.05)
    assert c.adaptive_dwell_s == c.adaptive_window_s / 2  # v1's rule
    assert c.adaptive_window_s + c.adaptive_dwell_s <= shortest
    assert (c.adaptive_window_s + 1) * 1.5 > shortest  # the longest whole-second window
    # and the v1 defaults, derived for 2 m, are not that
    v1 = ControllerParams()
    assert v1.adaptive_window_s > shortest and v1.adaptive_dense_above > c.adaptive_dense_above


# --- the commands the study doc pins -----------------------------------------------------------

def doc_commands() -> list[list[str]]:
    """The doc's command lines (inside its bash blocks), each as its words."""
    blocks = re.findall(r"```bash\n(.*?)```", DOC.read_text(), flags=re.S)
    lines = [line.strip() for block in blocks for line in block.replace("\\\n", " ").splitlines()]
    return [shlex.split(line) for line in lines if line.startswith("python ")]


def flag(words: list[str], name: str) -> str | None:
    return words[words.index(name) + 1] if name in words else None


def pinned_run(name: str) -> list[str]:
    runs = [w for w in doc_commands()
            if w[1] == "run_experiment.py" and flag(w, "--config") == rel(name)
            and "--check" not in w]
    assert len(runs) == 1, f"{name}: {len(runs)} pinned run commands in {DOC.name}"
    return runs[0]


SEQUENTIAL = sorted(n for n, f in EXPECTED.items() if f.max_pairs is not None)


@pytest.mark.parametrize("name", SEQUENTIAL)
def test_the_doc_pins_the_sequential_design_and_its_resume(name: str) -> None:
    facts = EXPECTED[name]
    words = pinned_run(name)
    assert "--until-decided" in words
    assert (flag(words, "--max-pairs"), flag(words, "--looks")) == (str(facts.max_pairs),
                                                                    str(facts.looks))
    out = flag(words, "--out")
    assert out == f"runs/{load_experiment(DECISIVE / name).config.name}"
    resumes = [w for w in doc_commands() if flag(w, "--resume") == out]
    assert len(resumes) == 1 and "--config" not in resumes[0]
    # the config's own comment gives the same design
    text = (DECISIVE / name).read_text()
    assert f"--max-pairs {facts.max_pairs} --looks {facts.looks}" in text
    assert f"--resume {out}" in text


def test_the_doc_pins_the_ablation_through_the_bench() -> None:
    name = "can_ablation_2.53.yaml"
    runs = [w for w in doc_commands() if w[1] == "bench/can_ablation.py"]
    assert [flag(w, "--config") for w in runs] == [rel(name)]
    assert f"bench/can_ablation.py --config {rel(name)}" in (DECISIVE / name).read_text()


RUN_EXPERIMENT = runexp.load()


def argv_of(words: list[str]) -> list[str]:
    """A doc command's arguments, its config paths made absolute (run from a scratch
    directory, its --out lands there, never in the repository)."""
    assert words[:2] == ["python", "run_experiment.py"], words
    return [str(REPO / w) if w.startswith("config/") else w for w in words[2:]]


def subprocess_cli(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(REPO / "run_experiment.py"), *argv],
                          capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("name", SEQUENTIAL)
def test_the_pinned_command_passes_check_and_writes_nothing(name: str, tmp_path: Path,
                                                            monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    code = RUN_EXPERIMENT.main([*argv_of(pinned_run(name)), "--check"])
    out = capsys.readouterr()
    assert code == 0, out.err
    facts = EXPECTED[name]
    assert f"--max-pairs {facts.max_pairs} --looks {facts.looks}" in out.out
    assert "config ok" in out.out and "nothing run" in out.out
    assert list(tmp_path.iterdir()) == []  # no runs/, no output directory


def bad_copy(name: str, folder: Path) -> Path:
    """The config with a misspelt key (medium.ir_rnage_m) added."""
    copy = folder / Path(name).name
    text = (DECISIVE / name).read_text()
    assert "\nmedium:\n" in text
    copy.write_text(text.replace("\nmedium:\n", "\nmedium:\n  ir_rnage_m: 0.40\n"))
    return copy


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_a_bad_key_in_a_copy_exits_2_naming_it(name: str, tmp_path: Path, monkeypatch,
                                               capsys) -> None:
    copy = bad_copy(name, tmp_path)
    monkeypatch.chdir(tmp_path)
    code = RUN_EXPERIMENT.main(["--config", str(copy), "--until-decided", "--max-pairs", "300",
                                "--check"])
    assert code == 2
    assert "medium.ir_rnage_m: unknown key" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [copy.name]


def test_the_exit_codes_as_a_process(tmp_path: Path) -> None:
    """The same two checks through a real process: the pinned command of the primary run with
    --check exits 0, its copy with a bad key exits 2."""
    good = subprocess_cli([*argv_of(pinned_run("paper_2.53.yaml")), "--check"], tmp_path)
    assert good.returncode == 0, good.stderr
    copy = bad_copy("paper_2.53.yaml", tmp_path)
    bad = subprocess_cli(["--config", str(copy), "--check"], tmp_path)
    assert bad.returncode == 2 and "medium.ir_rnage_m: unknown key" in bad.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [copy.name]


def test_check_refuses_a_sequential_design_without_can_and_cardinality(
        tmp_path, monkeypatch, capsys) -> None:
    """--check validates the sequential design too, not only the keys: a study of can and
    cardinality without cardinality is refused (exit 2), as the run itself would be."""
    monkeypatch.chdir(tmp_path)
    argv = [*argv_of(pinned_run("paper_2.53.yaml")), "--set", "algorithms=[can,adaptive]",
            "--check"]
    assert RUN_EXPERIMENT.main(argv) == 2
    assert "missing cardinality" in capsys.readouterr().err


# --- the v1 configs stay byte for byte ---------------------------------------------------------

# The study configs whose runs the v1 report holds (docs/REPRODUCTION_v1.md): issue 25 keeps
# them as they ran, and the decisive study adds new files beside them.
V1_SHA256 = {
    "config/paper_fig4.yaml":
        "fb9d560adb424106cf9ef90202534060858e84247af542c1e06b35351dacba52",
    "config/paper_table1.yaml":
        "99ca3805b60ccf40ee6159ef1c2dcc7215b16480aa1f4c59d37ad42ddad1f33b",
    "config/smoke.yaml":
        "bb63cc91b6f60f3fe09474a238f61a110e428ddaad151a56fe3484cad4125227",
    "config/sensitivity/ir_0.30.yaml":
        "56c6b925f4422646996451d206582a367a79e992285df40aa5d0f60ae763cac9",
    "config/sensitivity/ir_0.50.yaml":
        "c947a8cd9adc9493611de98be661c89b9515a9038f54188531bdc43e97eb1c00",
    "config/sensitivity/side_1.50.yaml":
        "508e3e00494d0c8ad73b0cea7484f73dc494de02471a1cc6016e98215bfd3bbc",
    "config/sensitivity/side_2.00.yaml":
        "472982f38e1baef002326afd50b62c9a6034216206dac11a3dd9c40d486a9771",
    "config/sensitivity/side_2.53.yaml":
        "a786549ff4494fa6892a7e28812ed0c23e4833fb3649210fc08d8994356d6a15",
    "config/sensitivity/side_3.00.yaml":
        "69447ee4b42ed7b243ead21dabc6d04d028de3d0c49a1c34e0eb9539b6128e67",
    "config/sensitivity/side_3.50.yaml":
        "853371cbb04a0eadd03d5743a62fd8e273e725e0d092e7eef415bb084861c1b6",
    "config/beyond/fig4.yaml":
        "baf109d03069507d2c167b2db8d0b1ddd1d39127a331e587fec0ec8720b8d01f",
    "config/beyond/side_1.50.yaml":
        "11642a6455ecc90575df3a54821ce69c7350a37130118dc207382e9dd5e50e7a",
    "config/beyond/side_2.00.yaml":
        "10205fcafd2b2ef50b0ca0ac33a85e38e2315de3b174576d4b406770ff5bee14",
    "config/beyond/side_2.53.yaml":
        "7ec64a8415bc5b9469ae3762b4d4c66f047eb24e1aeaa2b691c2da90e5bb4a14",
    "config/beyond/side_3.00.yaml":
        "dbed9630f600174cb279e0bd13edb3f2b20107e7f24876b8b69ff6ab24c709da",
    "config/beyond/side_3.50.yaml":
        "3d01377ac9a8d215c9d05e70b76a86f85763fe4310f9af6fee403cd1b57819f3",
}


def test_the_v1_study_configs_are_unchanged() -> None:
    found = {str(p.relative_to(REPO)) for folder in ("sensitivity", "beyond")
             for p in (REPO / "config" / folder).glob("*.yaml")}
    assert found <= set(V1_SHA256), sorted(found - set(V1_SHA256))
    changed = [name for name, digest in V1_SHA256.items()
               if hashlib.sha256((REPO / name).read_bytes()).hexdigest() != digest]
    assert changed == []
