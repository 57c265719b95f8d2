"""Building transition graphs from demonstrations: matchers and the explorer."""

from nsil.explore.explorer import (
    Exploration,
    explore,
    finish,
    graph_from_dataset,
    save_snapshots,
)
from nsil.explore.matchers import (
    DetectorMatcher,
    ImageMatcher,
    InteractiveMatcher,
    Matcher,
    Snapshot,
    matcher,
)

__all__ = [
    "DetectorMatcher",
    "Exploration",
    "ImageMatcher",
    "InteractiveMatcher",
    "Matcher",
    "Snapshot",
    "explore",
    "finish",
    "graph_from_dataset",
    "matcher",
    "save_snapshots",
]
