"""Runs: one validated configuration, one builder, one execution for every caller.

``RunConfig -> build(config) -> Run.execute(observers) -> RunResult``.
"""
