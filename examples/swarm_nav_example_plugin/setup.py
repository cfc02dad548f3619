"""swarm_nav_example_plugin: one algorithm registered in swarm_nav's entry-point group."""

from setuptools import find_packages, setup

PACKAGE = "swarm_nav_example_plugin"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="swarm_nav maintainers",
    maintainer_email="maintainers@swarm-nav.example.org",
    description="An example swarm_nav algorithm plugin (gradient_follower).",
    license="Apache-2.0",
    entry_points={
        # name = module:object; the name is what a config's `algorithms` lists.
        "swarm_nav.algorithms": [
            "gradient_follower = swarm_nav_example_plugin.gradient:GRADIENT_FOLLOWER",
        ],
    },
)
