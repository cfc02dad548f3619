"""An example swarm_nav algorithm plugin (docs/plugins.md in swarm_nav)."""
