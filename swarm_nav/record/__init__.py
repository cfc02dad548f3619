"""swarm_nav.record"""
