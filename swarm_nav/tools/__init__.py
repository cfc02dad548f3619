"""swarm_nav.tools"""
