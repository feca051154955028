"""The ArTuga in LiDAR point clouds (``artuga lidar detect``), on NumPy arrays."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _artuga

__all__ = ["LidarDetection", "detect", "FIELDS"]

FIELDS = ("x", "y", "z", "intensity", "ring", "reflectivity")
"""The column names a cloud array may hold, and their order when ``fields`` is not given."""


@dataclass(frozen=True, eq=False)
class LidarDetection:
    """One ArTuga in a cloud (the cloud's frame, metres), as ``artuga lidar detect --json``
    reports it."""

    id: Optional[int]
    """The id, or None when the code could not be read."""
    hamming: Optional[int]
    """Bits corrected, when the id was read."""
    centre: np.ndarray
    """(3,) centre from the square fit."""
    normal: np.ndarray
    """(3,) normal of the face, towards the sensor."""
    pose: Optional[np.ndarray]
    """(4, 4) M_{sensor,marker}, or None without a square fit."""
    centre_extremes: np.ndarray
    """(3,) the paper's centre: the mid-point of the filtered points' extremes."""
    confidence: float
    """How much to trust it (0..1): :func:`artuga.fuse`'s LiDAR weight."""
    points_on_marker: int
    side_m: float
    report: Dict[str, Any] = field(repr=False)
    """The whole report entry (agreement, planarity, cells, the sensor model's evidence)."""

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "LidarDetection":
        pose = d.get("pose")
        return cls(
            d["id"], d["hamming"], np.array(d["centre"], dtype=np.float64),
            np.array(d["normal"], dtype=np.float64),
            None if pose is None else np.array(pose, dtype=np.float64),
            np.array(d["centre_extremes"], dtype=np.float64), d["confidence"],
            d["points_on_marker"], d["side_m"], d,
        )


def detect(points: np.ndarray, dictionary: str = "4x4_50",
           length: Union[float, str] = 0.22, *, fields: Optional[Sequence[str]] = None,
           min_intensity: Optional[float] = None, sensor: Optional[str] = None,
           columns: Optional[int] = None, seed: int = 0) -> List[LidarDetection]:
    """The ArTuga markers in a point cloud: an (N, K) array, or an organised (H, W, K) one
    (rows = beams), float32 or float64, whose K columns are ``fields`` (default the first K of
    x, y, z, intensity, ring, reflectivity). A point at NaN or (0, 0, 0) is no return.
    ``length``: the marker side (metres or ``"22cm"``); ``min_intensity``: the high-pass
    threshold in sensor units (default Otsu's); ``sensor`` (e.g. ``"os1-64"``) and ``columns``:
    the sensor model of ``lidar detect --sensor``."""
    shape = getattr(points, "shape", ())
    k = shape[-1] if len(shape) >= 2 else 0
    names = list(fields) if fields is not None else list(FIELDS[: max(4, min(k, 6))])
    found = _artuga.lidar_detect(points, names, dictionary, _artuga.length_m(length),
                                 None if min_intensity is None else float(min_intensity), sensor,
                                 columns, int(seed))
    return [LidarDetection._from(d) for d in found]
