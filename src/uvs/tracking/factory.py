"""Trackers by name: ``make_tracker("esm", am="ncc", ssm="homography", resolution=50, ...)``."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from uvs.errors import ParameterError, choice, in_range
from uvs.protocols import Tracker
from uvs.tracking.am import make_am
from uvs.tracking.composite import FITS, Cascade, Parallel, PatchGrid, Pyramid
from uvs.tracking.guard import FailureDetector
from uvs.tracking.hierarchical import HIERARCHY, check_hierarchy, hierarchical
from uvs.tracking.opencv import BoxTracker, ECCTracker, LKTracker
from uvs.tracking.particle import ParticleFilter
from uvs.tracking.parts import SearchMethod
from uvs.tracking.problem import Model
from uvs.tracking.recovering import Recovering
from uvs.tracking.redetect import MatchDetector
from uvs.tracking.registration import RegistrationTracker
from uvs.tracking.search import ESM, ForwardAdditive, ForwardCompositional, InverseCompositional
from uvs.tracking.ssm import TRANSLATION, make_ssm

SEARCH_METHODS = (
    "fa",
    "fc",
    "ic",
    "esm",
    "pf",
    "pffc",
    "lmes",
    "hierarchical",
    "cascade",
    "parallel",
)
ITERATIVE = ("fa", "fc", "ic", "esm")
ALIASES = {"falk": "fa", "fclk": "fc", "iclk": "ic"}
OPENCV_TRACKERS = ("lk", "csrt", "kcf", "mosse", "mil", "ecc")
TRACKERS = SEARCH_METHODS + tuple(ALIASES) + OPENCV_TRACKERS
# The default tracker, everywhere a tracker name is optional: ESM on ZNCC and a homography.
DEFAULT_TRACKER, DEFAULT_AM, DEFAULT_SSM = "esm", "ncc", "homography"
PARTIAL_KEPT = 0.06  # the translation fallback fits on as few as this share of the grid's blocks


def _integer(name: str, value: int, low: int, high: int) -> int:
    if int(value) != value:
        raise ParameterError(name, value, f"an integer in [{low}, {high}]")
    return int(in_range(name, value, low, high))


@dataclass(frozen=True)
class RegistrationParams:
    """Parameters of registration trackers (MTF's names and defaults where MTF has them)."""

    resolution: int = 50  # sampling grid resolution x resolution
    inset: float = 0.1  # the grid covers the region shrunk by this fraction per side (0: all)
    max_iterations: int = 30
    epsilon: float = 1e-4  # stop when the summed squared corner motion is below this (px^2)
    # weight out occluded parts of the grid (None: for all but IC, whose fixed template Jacobian
    # converges from farther without it)
    robust: bool | None = None
    levels: int = 1  # pyramid levels (1 = no pyramid)
    level_scale: float = 0.5
    blur_sigma: float = 1.0  # Gaussian pre-smoothing (px); 0 = none
    min_score: float | None = None  # AM similarity below which ok = False (None: the AM's)
    point_size: float = 40.0  # side of the square tracked around a point region (px)
    particles: int = 200
    pf_iterations: int = 5
    pf_sigma: float = 6.0  # corner noise of the particle filter (px)
    pf_resolution: int = 25  # the particles' likelihood grid (coarser than the main grid: speed)
    grid: int = 5  # LMES: grid x grid patch trackers
    patch_resolution: int = 10
    patch_iterations: int = 10
    fit: str = "lmeds"  # LMES robust fit: lmeds or ransac
    parts: tuple[str, ...] = ("esm", "ic")  # members of "cascade" / "parallel"
    # "hierarchical": the SSMs (rising DOF) searched before the tracker's ssm, and their search
    hierarchy: tuple[str, ...] = HIERARCHY
    hierarchy_search: str = "esm"
    seed: int = 0

    def __post_init__(self) -> None:
        _integer("resolution", self.resolution, 4, 150)
        in_range("inset", self.inset, 0.0, 0.4)
        _integer("max_iterations", self.max_iterations, 1, 1000)
        if self.robust not in (None, True, False):
            raise ParameterError(
                "robust", self.robust, "True, False or None (None: on for all but IC)"
            )
        in_range("epsilon", self.epsilon, 0.0, 1e3)
        _integer("levels", self.levels, 1, 6)
        in_range("level_scale", self.level_scale, 0.1, 0.9)
        in_range("blur_sigma", self.blur_sigma, 0.0, 10.0)
        if self.min_score is not None:
            in_range("min_score", self.min_score, -1.0, 1.0)
        in_range("point_size", self.point_size, 8.0, 1e4)
        _integer("particles", self.particles, 2, 10000)
        _integer("pf_iterations", self.pf_iterations, 1, 100)
        _integer("pf_resolution", self.pf_resolution, 4, 150)
        in_range("pf_sigma", self.pf_sigma, 0.0, 1e3, low_open=True)
        _integer("grid", self.grid, 2, 20)
        _integer("patch_resolution", self.patch_resolution, 4, 50)
        _integer("patch_iterations", self.patch_iterations, 1, 1000)
        choice("fit", self.fit, FITS)
        for part in self.parts:
            choice("parts", part, [m for m in SEARCH_METHODS if m not in ("cascade", "parallel")])
        if len(self.parts) < 1:
            raise ParameterError("parts", self.parts, "at least one search method")
        check_hierarchy(self.hierarchy)
        choice("hierarchy_search", self.hierarchy_search, ITERATIVE)


def build_search(
    name: str, model: Model, params: RegistrationParams, rng: np.random.Generator
) -> SearchMethod:
    """The search method ``name`` on ``model``, inside a pyramid when ``params.levels > 1``."""
    name = ALIASES.get(name, name)
    choice("tracker", name, SEARCH_METHODS + tuple(ALIASES))
    if params.levels > 1:
        levels = [_search(name, model, params, rng) for _ in range(params.levels)]
        return Pyramid(levels, params.level_scale)
    return _search(name, model, params, rng)


def _search(
    name: str, model: Model, p: RegistrationParams, rng: np.random.Generator
) -> SearchMethod:
    iterative = {
        "fa": ForwardAdditive,
        "fc": ForwardCompositional,
        "ic": InverseCompositional,
        "esm": ESM,
    }
    if name in iterative:
        robust = name != "ic" if p.robust is None else p.robust
        return iterative[name](model, p.max_iterations, p.epsilon, robust)
    if name == "pf":
        coarse = Model(model.ssm, model.am, p.pf_resolution, p.inset)
        return ParticleFilter(coarse, rng, p.particles, p.pf_iterations, p.pf_sigma)
    if name == "pffc":
        return Cascade([_search("pf", model, p, rng), _search("fc", model, p, rng)])
    if name == "hierarchical":
        coarse = replace(p, robust=False)  # the lower levels (see uvs.tracking.hierarchical)

        def level(level_model: Model, last: bool) -> SearchMethod:
            return _search(p.hierarchy_search, level_model, p if last else coarse, rng)

        return hierarchical(model, p.hierarchy, level)
    if name == "lmes":
        patch_model = Model(TRANSLATION, model.am, p.patch_resolution)

        def patch() -> SearchMethod:
            return InverseCompositional(patch_model, p.patch_iterations, p.epsilon, robust=False)

        grid = PatchGrid(model, patch, p.grid, p.fit)
        return Cascade([grid, _search("esm", model, p, rng)])
    members = [_search(part, model, p, rng) for part in p.parts]
    return Cascade(members) if name == "cascade" else Parallel(members)


# The RegistrationParams each search method uses (the rest are shared by all): an option a
# tracker does not use is an error, not silently ignored.
_ITERATIVE = frozenset({"max_iterations", "epsilon", "robust"})
_PF = frozenset({"particles", "pf_iterations", "pf_sigma", "pf_resolution", "seed"})
_LMES = frozenset({"grid", "patch_resolution", "patch_iterations", "fit"}) | _ITERATIVE
SEARCH_OPTIONS = {
    "fa": _ITERATIVE,
    "fc": _ITERATIVE,
    "ic": _ITERATIVE,
    "esm": _ITERATIVE,
    "pf": _PF,
    "pffc": _PF | _ITERATIVE,
    "lmes": _LMES,
    "hierarchical": _ITERATIVE | {"hierarchy", "hierarchy_search"},
}
_SPECIFIC = frozenset().union(*SEARCH_OPTIONS.values()) | {"parts"}


def _used_options(name: str, parts: tuple[str, ...]) -> frozenset[str]:
    if name in ("cascade", "parallel"):
        return frozenset({"parts"}).union(*(SEARCH_OPTIONS[part] for part in parts))
    return SEARCH_OPTIONS[name]


def make_tracker(
    name: str = DEFAULT_TRACKER,
    *,
    am: str | None = None,
    ssm: str | None = None,
    redetect: bool | None = None,
    fallback: bool | None = None,
    **options: object,
) -> Tracker:
    """A tracker by name: a search method (fa, fc, ic, esm, pf, pffc, lmes, hierarchical,
    cascade, parallel) on ``am`` x ``ssm`` (default :data:`DEFAULT_AM` x :data:`DEFAULT_SSM`) with
    :class:`RegistrationParams` ``options``, or an OpenCV tracker (lk, csrt, kcf, mosse, mil,
    ecc) with its constructor's options (ECC takes ``ssm`` affine or homography, no ``am``).

    Registration trackers come inside :class:`~.recovering.Recovering`: failure detection always,
    re-detection while lost unless ``redetect`` is False, and a translation fit of the last good
    warp for a partly hidden target unless ``fallback`` is False (it holds a mostly hidden target
    where a homography shrinks onto what shows). OpenCV trackers come bare unless ``redetect``
    is True (then wrapped the same way) or False (failure detection only), and take no
    ``fallback``. Options a tracker does not use raise :class:`~uvs.errors.ParameterError`.
    """
    choice("tracker", name, TRACKERS)
    name = ALIASES.get(name, name)
    if name in OPENCV_TRACKERS:
        if fallback:
            raise ParameterError("fallback", fallback, "off for OpenCV trackers (no warp to keep)")
        tracker = _opencv_tracker(name, am, ssm, options)
        point_size = float(options.get("point_size", RegistrationParams.point_size))
        return tracker if redetect is None else _recovering(tracker, redetect, point_size)
    known = {f.name for f in fields(RegistrationParams)}
    for key in options:
        if key not in known:
            raise ParameterError(
                key, options[key], f"one of the options {', '.join(sorted(known))}"
            )
    params = RegistrationParams(**options)  # type: ignore[arg-type]
    unused = (set(options) & _SPECIFIC) - _used_options(name, params.parts)
    if unused:
        key = sorted(unused)[0]
        raise ParameterError(key, options[key], f"an option {name} uses (it does not use {key})")
    appearance = make_am(DEFAULT_AM if am is None else am)
    model = Model(
        make_ssm(DEFAULT_SSM if ssm is None else ssm), appearance, params.resolution, params.inset
    )
    search = build_search(name, model, params, np.random.default_rng(params.seed))
    min_score = appearance.min_score if params.min_score is None else params.min_score
    tracker = RegistrationTracker(search, min_score, params.blur_sigma, params.point_size)
    partial = None
    if fallback is not False:  # ESM on a translation of the last good warp, robust to PARTIAL_KEPT
        translation = Model(TRANSLATION, appearance, params.resolution, params.inset)
        shift = ESM(translation, params.max_iterations, params.epsilon, True, PARTIAL_KEPT)
        # no score of its own: the partly hidden patch scores low; the failure detector judges it
        partial = RegistrationTracker(shift, -np.inf, params.blur_sigma, params.point_size)
    return _recovering(tracker, True if redetect is None else redetect, params.point_size, partial)


def _recovering(
    tracker: Tracker, redetect: bool, point_size: float, partial: Tracker | None = None
) -> Recovering:
    redetector = MatchDetector() if redetect else None
    return Recovering(tracker, FailureDetector(), redetector, point_size, partial)


def _opencv_tracker(
    name: str, am: str | None, ssm: str | None, options: dict[str, object]
) -> Tracker:
    if am is not None:
        raise ParameterError("am", am, f"no am for {name} (OpenCV trackers have their own)")
    if ssm is not None:
        if name != "ecc":
            raise ParameterError("ssm", ssm, f"no ssm for {name} (only ecc takes one)")
        options = {**options, "ssm": ssm}
    cls = {"lk": LKTracker, "ecc": ECCTracker}.get(name)
    try:
        return cls(**options) if cls is not None else BoxTracker(name, **options)  # type: ignore[arg-type]
    except TypeError as exc:
        raise ParameterError(
            "options", sorted(options), f"options {name} accepts ({exc})"
        ) from None
