"""Skills from demonstrations: action steps (:mod:`nsil.skills.segment`) and the oracle that
filters and re-expresses observations for each grounded operator
(:mod:`nsil.skills.oracle`), narrowed per step to the objects it goes to
(:mod:`nsil.skills.focus`)."""

from nsil.skills.focus import focus
from nsil.skills.oracle import View, changed_parameters, gamma
from nsil.skills.segment import Segmentation, SegmentationError, Step, segment

__all__ = [
    "Segmentation",
    "SegmentationError",
    "Step",
    "View",
    "changed_parameters",
    "focus",
    "gamma",
    "segment",
]
