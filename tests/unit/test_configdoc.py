"""docs/configuration.md is generated from the config models and must be current."""

from swarm_nav.experiment.configdoc import DOC, render


def test_configuration_reference_is_current() -> None:
    assert DOC.read_text() == render(), (
        "docs/configuration.md is stale: run python -m swarm_nav.experiment.configdoc")


def test_every_section_and_key_is_documented() -> None:
    text = render()
    for key in ("medium.ir_range_m", "controller.freshness_window", "placement.mode",
                "runtime.unresponsive_timeout_s", "timing.time_limit_s", "populations"):
        assert f"`{key}`" in text
