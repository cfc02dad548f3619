"""swarm_nav: cardinality-constrained communication-assisted navigation for sparse swarms."""

__version__ = "0.1.0"
