"""swarm_nav.world"""
