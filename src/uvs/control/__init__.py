"""The UVS core: the control law (solve, limits, Broyden) apart from the one servo loop, the
exploratory Jacobian, solvers, waypoints, a moving goal, the run's stop and pause signal, records.

Knows nothing of any backend: it talks to an ``Arm`` and a ``FeatureSource``.
"""
