"""swarm_nav.controllers"""
