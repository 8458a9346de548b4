"""Trackers behind one protocol (:class:`uvs.protocols.Tracker`).

Registration-based trackers in the style of MTF (Singh 2018) are built from three swappable parts:
a state-space model (:mod:`.ssm`: translation, similarity, affine, homography), an appearance
model (:mod:`.am`: SSD, ZNCC) and a search method (:mod:`.search`: FALK, FCLK, ICLK, ESM;
:mod:`.particle`: particle filter; :mod:`.composite`: pyramid, cascade, parallel, LMES patch grid).
OpenCV's trackers (:mod:`.opencv`: pyramidal LK, CSRT, KCF, MOSSE, MIL, ECC) share the protocol.
Build any of them by name with :func:`make_tracker`; the default is the seed's LMES + NCC +
homography.
"""

from uvs.tracking.factory import (
    DEFAULT_TRACKER,
    OPENCV_TRACKERS,
    SEARCH_METHODS,
    TRACKERS,
    RegistrationParams,
    make_tracker,
)
from uvs.tracking.registration import RegistrationTracker

__all__ = [
    "DEFAULT_TRACKER",
    "OPENCV_TRACKERS",
    "SEARCH_METHODS",
    "TRACKERS",
    "RegistrationParams",
    "RegistrationTracker",
    "make_tracker",
]
