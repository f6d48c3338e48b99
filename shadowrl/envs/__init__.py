"""Environments. ``import shadowrl`` registers ``shadowrl/ReachAvoid-v0`` (time limit 100)."""

from shadowrl.envs.reach_avoid import ReachAvoidEnv, draw_scenario, segments_intersect

__all__ = ["ReachAvoidEnv", "draw_scenario", "segments_intersect"]
