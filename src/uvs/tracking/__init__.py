"""Trackers behind one protocol (:class:`uvs.protocols.Tracker`).

Registration-based trackers in the style of MTF (Singh 2018) are built from three swappable parts:
a state-space model (:mod:`.ssm`: translation, similarity, affine, homography), an appearance
model (:mod:`.am`: SSD, ZNCC) and a search method (:mod:`.search`: FALK, FCLK, ICLK, ESM;
:mod:`.particle`: particle filter; :mod:`.composite`: pyramid, cascade, parallel, LMES patch grid;
:mod:`.hierarchical`: translation, then similarity, then the tracker's SSM).
OpenCV's trackers (:mod:`.opencv`: pyramidal LK, CSRT, KCF, MOSSE, MIL, ECC) share the protocol.
The parts' protocols are in :mod:`.parts`. Build any tracker by name with :func:`make_tracker`;
the default (:data:`DEFAULT_TRACKER`, :data:`DEFAULT_AM`, :data:`DEFAULT_SSM`) is ESM + NCC +
homography. Registration trackers come inside :class:`Recovering` (:mod:`.recovering`): a failure
detector that does not trust the tracker's score (:mod:`.guard`) and re-detection while lost
(:mod:`.redetect`).
"""

from uvs.tracking.factory import (
    DEFAULT_AM,
    DEFAULT_SSM,
    DEFAULT_TRACKER,
    OPENCV_TRACKERS,
    SEARCH_METHODS,
    TRACKERS,
    RegistrationParams,
    make_tracker,
)
from uvs.tracking.parts import AppearanceModel, SearchMethod, StateSpaceModel
from uvs.tracking.recovering import Recovering
from uvs.tracking.registration import RegistrationTracker

__all__ = [
    "DEFAULT_AM",
    "DEFAULT_SSM",
    "DEFAULT_TRACKER",
    "OPENCV_TRACKERS",
    "SEARCH_METHODS",
    "TRACKERS",
    "AppearanceModel",
    "Recovering",
    "RegistrationParams",
    "RegistrationTracker",
    "SearchMethod",
    "StateSpaceModel",
    "make_tracker",
]
