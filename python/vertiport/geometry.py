"""The geometry kernel vectorised over numpy arrays."""

from __future__ import annotations

import os

from . import _vertiport

DEFAULT_VERTIPORT = os.path.join(_vertiport.source_dir, "data", "vertiport.yaml")
_structures = {}


def signed_distance(points, vertiport=DEFAULT_VERTIPORT):
    """Signed distance of every point (array (..., 3), m) to the nearest structure surface
    (negative inside), and that component's index: (distances (...), components (...)); the
    numbers of `vertiport geometry-distances`."""
    path = os.fspath(vertiport)
    if path not in _structures:
        _structures[path] = _vertiport.Structure(path)
    return _structures[path].signed_distance(points)


