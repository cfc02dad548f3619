"""swarm_nav.world: the pure simulation of the arena (no rclpy, no messages).

world.World is the entry point: one trial's arena advanced in lockstep ticks. Behind it:
physics (pymunk, the only module that imports it), kinematics (wheel limits), geometry (poses
as complex arrays, shared per tick), proximity (IR rays), medium (IR range-and-bearing) and
referee (success and timeout). Importing this package imports none of them.
"""
