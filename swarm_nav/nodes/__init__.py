"""swarm_nav.nodes"""
