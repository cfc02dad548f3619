"""swarm_nav.analysis"""
