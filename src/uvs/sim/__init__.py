"""Simulated worlds. ``geometric``: a kinematic arm and projected points, no images."""
