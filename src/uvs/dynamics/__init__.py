"""Data-driven inverse dynamics of the WAM: excitation, recording, models, evaluation, use.

Needs the ``sim`` extra for the simulated plant and the ``dynamics`` extra (torch) for the
learned models.
"""
