"""The UVS core: Jacobian estimation, solvers, waypoints, features and the servo loop.

Knows nothing of any backend: it talks to an ``Arm`` and a ``FeatureSource``.
"""
