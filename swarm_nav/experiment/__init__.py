"""swarm_nav.experiment"""
