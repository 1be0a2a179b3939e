"""Simulated scaffolds, sites and scans with known truth: how scaffscan tests itself."""

from scaffscan.synth._place import place, placement
from scaffscan.synth._site import SceneMesh, Site

__all__ = ["SceneMesh", "Site", "place", "placement"]
