"""config/foxglove/swarm_nav.json: a Foxglove layout that names only what the trial publishes."""

from __future__ import annotations

import json
import re
from pathlib import Path

from swarm_nav.core import types as t
from swarm_nav.record.cdr import ARENA_FRAME

REPO = Path(__file__).resolve().parents[2]
LAYOUT = REPO / "config" / "foxglove" / "swarm_nav.json"
MSG_DIR = REPO / "msg_defs" / "msg"
TOPIC_TYPES = {t.TX_TOPIC: "NavMessage", t.STATE_TOPIC: "WorldState",
               t.EVENTS_TOPIC: "TrialEvent"}
# A Foxglove message path: /topic{field==value}.field
PATH = re.compile(r"^(?P<topic>/[\w/]+?)(?:\{(?P<filter>\w+)==(?P<value>\d+)\})?"
                  r"(?:\.(?P<field>\w+))?$")


def load() -> dict:
    return json.loads(LAYOUT.read_text())


def leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return leaves(node["first"]) + leaves(node["second"])


def msg_fields(name: str) -> dict[str, str]:
    """Field name -> type, and constant name -> value, of one of our .msg files."""
    out = {}
    for line in (MSG_DIR / f"{name}.msg").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        kind, rest = line.split(None, 1)
        if "=" in rest:
            constant, value = rest.split("=", 1)
            out[constant.strip()] = value.strip()
        else:
            out[rest.strip()] = kind
    return out


def test_every_panel_is_placed_and_configured() -> None:
    layout = load()
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    kinds = {panel.split("!")[0] for panel in layout["configById"]}
    assert kinds == {"3D", "Plot", "StateTransitions", "RawMessages"}


def test_the_3d_panel_shows_the_markers_and_the_map_in_the_arena_frame() -> None:
    from swarm_nav.record.mapgrid import MAP_TOPIC

    (panel,) = [c for k, c in load()["configById"].items() if k.startswith("3D!")]
    assert panel["followTf"] == ARENA_FRAME
    # /map only exists with arena.map (record/mapgrid.py); without it the entry shows nothing.
    assert panel["topics"] == {t.MARKERS_TOPIC: {"visible": True}, MAP_TOPIC: {"visible": True}}
    assert panel["layers"]["grid"]["frameId"] == ARENA_FRAME


def test_message_paths_name_real_topics_and_fields() -> None:
    paths = []
    for key, config in load()["configById"].items():
        paths += [p["value"] for p in config.get("paths", [])]
        if "topicPath" in config:
            paths.append(config["topicPath"])
        if key.startswith(("Plot!", "StateTransitions!")):  # over sim time (header stamps)
            assert all(p["timestampMethod"] == "headerStamp" for p in config["paths"])
    assert paths
    plotted = set()
    for path in paths:
        match = PATH.match(path)
        assert match, path
        fields = msg_fields(TOPIC_TYPES[match["topic"]])
        if match["filter"]:
            assert match["filter"] in fields, path
        if match["field"]:
            assert match["field"] in fields, path
            plotted.add((match["topic"], match["filter"], match["value"], match["field"]))
    nav = msg_fields("NavMessage")
    d = nav["ROLE_D"]
    assert {(t.TX_TOPIC, "role", d, "distance_m"), (t.TX_TOPIC, "role", d, "cardinality"),
            (t.EVENTS_TOPIC, None, None, "kind")} <= plotted
