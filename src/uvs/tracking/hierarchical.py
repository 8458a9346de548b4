"""Hierarchical state-space models (MTF's hierarchical SSM tracker, seed 2.2.2): the same search
method on warps of rising DOF, translation, then similarity (or affine), then the tracker's SSM,
each level starting from the level below's result.

A low-DOF level converges from farther (fewer parameters to get wrong on a large motion); the
next refines its result with the DOF it lacks. The last level gives the state and the score,
and only it weighs out occluded parts: a lower level's residual always shows the DOF it lacks,
which a robust search would take for an occluder (and search again, reweighted, for nothing).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from uvs.errors import ParameterError, choice
from uvs.tracking.composite import Cascade
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import Model
from uvs.tracking.ssm import SSMS

# the levels below the tracker's SSM by default (homography: translation, similarity, homography)
HIERARCHY = ("translation", "similarity")


def check_hierarchy(levels: Sequence[str]) -> tuple[str, ...]:
    """``levels`` as a tuple, when they are SSM names of strictly rising DOF."""
    for level in levels:
        choice("hierarchy", level, SSMS)
    dofs = [SSMS[level].n for level in levels]
    if not levels or any(b <= a for a, b in zip(dofs, dofs[1:], strict=False)):
        raise ParameterError("hierarchy", tuple(levels), "SSM names of rising DOF")
    return tuple(levels)


def hierarchical(
    model: Model, levels: Sequence[str], make_level: Callable[[Model, bool], SearchMethod]
) -> Cascade:
    """``make_level(level_model, last)`` on each SSM of ``levels`` (rising DOF, all below
    ``model``'s), then on ``model`` itself (``last`` True), as one cascade: each level's result
    starts the next."""
    check_hierarchy(levels)
    if SSMS[levels[-1]].n >= model.ssm.n:
        raise ParameterError(
            "hierarchy",
            tuple(levels),
            f"SSMs of fewer DOF than the tracker's ssm ({model.ssm.name}: {model.ssm.n})",
        )
    below = [Model(SSMS[level], model.am, model.resolution, model.inset) for level in levels]
    return Cascade([*(make_level(level, False) for level in below), make_level(model, True)])
