"""ament_python package swarm_nav: builds with colcon in a Jazzy workspace and with pip in .venv."""

import os

from setuptools import find_packages, setup

PACKAGE = "swarm_nav"


def config_files() -> list[tuple[str, list[str]]]:
    """Every file under config/ (study configs in subfolders too), to share/swarm_nav/config."""
    out = []
    for folder, _, names in sorted(os.walk("config")):
        files = sorted(os.path.join(folder, n) for n in names)
        if files:
            out.append((f"share/{PACKAGE}/{folder}", files))
    return out


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *config_files(),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="swarm_nav maintainers",
    maintainer_email="maintainers@swarm-nav.example.org",
    description="Cardinality-constrained communication-assisted navigation for sparse swarms.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "world_node = swarm_nav.nodes.world_node:main",
            "robot_node = swarm_nav.nodes.robot_node:main",
            "recorder_node = swarm_nav.nodes.recorder_node:main",
            "foxglove_bridge_node = swarm_nav.nodes.foxglove_bridge_node:main",
            "epuck_bridge_node = swarm_nav.nodes.epuck_bridge_node:main",
            "swarm-nav = swarm_nav.tools.cli:main",
        ],
        # The built-in algorithms, registered as a plugin registers its own (docs/plugins.md;
        # swarm_nav/controllers/builtin.py ENTRY_POINTS is the same list).
        "swarm_nav.algorithms": [
            f"{name} = swarm_nav.controllers.builtin:{name.upper()}"
            for name in ("random_walk", "random_walk_homing", "can", "cardinality", "adaptive",
                         "hoff_cardinality")
        ],
    },
)
