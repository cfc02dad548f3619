"""The decisive study's runs carried in the repository (docs/study_data/, docs/DECISIVE_STUDY.md
"Carrying a run across sessions and machines") are runs of the committed, pre-registered
configs: each archive holds one run directory whose config digest is the one its committed
config gives today, every trial in it carries that digest and the trial id its factors name,
and no trial is there twice. An archive made from an edited config, or a config edited after
its run began, fails here (a new design is a new, named config)."""

from __future__ import annotations

import json
import tarfile
from pathlib import Path

import pytest

from swarm_nav.experiment.config import load_experiment

REPO = Path(__file__).resolve().parents[2]
ARCHIVES = sorted((REPO / "docs" / "study_data").glob("*.tar.xz"))


def members(archive: Path) -> dict[str, bytes]:
    with tarfile.open(archive, "r:xz") as tar:
        return {m.name: tar.extractfile(m).read() for m in tar.getmembers() if m.isfile()}


@pytest.mark.parametrize("archive", ARCHIVES, ids=[a.name for a in ARCHIVES])
def test_an_archived_run_is_a_run_of_its_committed_config(archive: Path) -> None:
    run = archive.name.removesuffix(".tar.xz")
    files = members(archive)
    assert {name.split("/", 1)[0] for name in files} == {run}
    run_json = json.loads(files[f"{run}/run.json"])
    source = REPO / run_json["config_source"]
    assert source.is_relative_to(REPO / "config" / "decisive"), run_json["config_source"]
    digest = load_experiment(source).digest
    assert run_json["config_digest"] == digest
    trials = {name: json.loads(data) for name, data in files.items()
              if name.endswith("/trial.json")}
    assert trials, f"{archive.name} holds no finished trial"
    for name, trial in trials.items():
        assert trial["config_digest"] == digest, name
        ident = (f"{trial['algorithm']}-n{trial['population']:02d}"
                 f"-a{trial['arrangement']:02d}-r{trial['repeat']:02d}")
        assert name == f"{run}/trials/{ident}/trial.json"


def test_the_study_doc_names_where_the_archives_are() -> None:
    doc = (REPO / "docs" / "DECISIVE_STUDY.md").read_text()
    assert "docs/study_data/$run.tar.xz" in doc
    for archive in ARCHIVES:
        assert archive.name.removesuffix(".tar.xz").startswith("decisive_")
