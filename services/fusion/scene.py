"""The still scene around a tracked person: voxels whose points stayed away from the body.

A chair behind a person who sits down stands beside their legs: as the shins fold under
the seat, a fit takes the chair's legs and the seat's edge for the shins (they cover more
points than the true shins, which the thighs half hide).  The chair was there, and still,
before the person sat: a voxel of the cloud that has held points in ``frames`` frames, none
of them nearer than ``margin`` to the fitted body, is the scene's, and its points are left
out of the next fit.  A voxel the body comes near starts over.  Only the voxels around the
body are kept (the fit's reach): the rest of the cloud is not fitted anyway, and a person
who walks on leaves theirs behind.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from services.fusion.icp import in_box

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

_BITS = 21  # per axis of a voxel's key: ±2**20 voxels, ±31 km at 3 cm


class StillScene:
    """Counts, per voxel around the body, the frames its points stayed away from it.

    Parameters
    ----------
    voxel : float
        Edge of a voxel, metres.
    frames : int
        Frames with points, all away from the body, after which a voxel is the scene's.
    margin : float
        A point nearer than this (metres) to the fitted body is the body's.

    Attributes
    ----------
    keys_ : ndarray of int64
        The voxels around the body that have held points, sorted.
    counts_ : ndarray of int64
        For each of ``keys_``, the updates its points stayed away from the body since one
        came near.
    box_ : tuple of two arrays, or None
        The region of the last update (lower and upper corner); None before the first.
    """

    def __init__(self, voxel: float = 0.03, frames: int = 3, margin: float = 0.04) -> None:
        if voxel <= 0 or frames < 1 or margin < 0:
            raise ValueError(
                f"still scene: voxel > 0, frames >= 1 and margin >= 0 expected, got "
                f"{voxel}, {frames}, {margin}"
            )
        self.voxel = voxel
        self.frames = frames
        self.margin = margin
        self.keys_ = np.zeros(0, np.int64)
        self.counts_ = np.zeros(0, np.int64)
        self.box_: tuple[Array, Array] | None = None

    def mask(self, points: Array) -> Mask:
        """Which of ``points`` lie in the scene's voxels."""
        out = np.zeros(len(points), bool)
        if self.box_ is None or not len(self.keys_):
            return out
        inside = in_box(points, self.box_)
        still = self.keys_[self.counts_ >= self.frames]
        out[inside] = _member(self._keys(points[inside]), still)
        return out

    def update(
        self, points: Array, box: tuple[Array, Array], distance: Callable[[Array], Array]
    ) -> StillScene:
        """Count one frame: ``points`` (all of them, the scene's included) and the region
        ``box`` around the body; ``distance`` gives the fitted body's distance of the
        points in the box (the only ones it is asked about: it is the costly part)."""
        inside = points[in_box(points, box)]
        keys = self._keys(inside)
        occupied = np.unique(keys)
        near = np.unique(keys[distance(inside) < self.margin])
        # a voxel that shows no point this frame keeps its count: the sensor's noise
        # moves a surface's points across voxels from frame to frame
        kept = self.keys_[in_box(self._centres(self.keys_), box) & ~_member(self.keys_, occupied)]
        keys = np.concatenate([occupied, kept])
        counts = self._counts_of(keys)
        counts[: len(occupied)] += 1
        counts[_member(keys, near)] = 0
        order = np.argsort(keys)
        self.keys_, self.counts_, self.box_ = keys[order], counts[order], box
        return self

    def _counts_of(self, keys: NDArray[np.int64]) -> NDArray[np.int64]:
        """The counts of ``keys`` so far (0 for a voxel not seen before)."""
        at, known = _lookup(keys, self.keys_)
        counts = np.zeros(len(keys), np.int64)
        counts[known] = self.counts_[at[known]]
        return counts

    def _centres(self, keys: NDArray[np.int64]) -> Array:
        mask = (1 << _BITS) - 1
        index = np.stack([keys >> (2 * _BITS), (keys >> _BITS) & mask, keys & mask], axis=1)
        return (index - (1 << (_BITS - 1)) + 0.5) * self.voxel

    def _keys(self, points: Array) -> NDArray[np.int64]:
        index = np.floor(points / self.voxel).astype(np.int64) + (1 << (_BITS - 1))
        return (index[:, 0] << (2 * _BITS)) | (index[:, 1] << _BITS) | index[:, 2]


def _lookup(
    keys: NDArray[np.int64], sorted_keys: NDArray[np.int64]
) -> tuple[NDArray[np.int64], Mask]:
    """Where each of ``keys`` is in ``sorted_keys`` (sorted, unique), and whether it is."""
    if not len(sorted_keys):
        return np.zeros(len(keys), np.int64), np.zeros(len(keys), bool)
    at = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return at, sorted_keys[at] == keys


def _member(keys: NDArray[np.int64], sorted_keys: NDArray[np.int64]) -> Mask:
    """Which of ``keys`` are in ``sorted_keys`` (sorted, unique)."""
    return _lookup(keys, sorted_keys)[1]
