"""Symbol grounding: learned predicates read from scenes (:mod:`nsil.grounding.grounder`).

Light to import: torch is loaded only when a grounding is trained or loaded.
"""

from nsil.grounding.grounder import Grounding, Report, arranged_scenes, recorded_scenes, truth
from nsil.grounding.scene import Layout, Scene, layout_of

__all__ = [
    "Grounding",
    "Layout",
    "Report",
    "Scene",
    "arranged_scenes",
    "layout_of",
    "recorded_scenes",
    "truth",
]
