"""The people in view as kernel-tracked ellipses, frame by frame (Zivkovic et al., seed §5.1).

A person's track starts from his face: the ellipse of an upright body below it, in a
standing person's proportions (:class:`Settings`), with his looks (the 8 × 8 hue–saturation
histogram, seed §6.1) from that frame.  A mean-shift Kalman filter
(:class:`~services.perception.kernel_tracking.KalmanTracker`) follows it on colour alone
(the camera moves with the head: there is no background model).  The faces keep the
tracks on their people, as face detections steer Rackham's trackers (seed lines
1875–2100): each face goes to the track whose centre lies nearest in the body it would
start, and moves that track back onto the body when it has drifted more than a
standard deviation from it; a face no track takes starts a new one.  The Bhattacharyya
coefficient of a track's histogram with his looks is its confidence; a track ends when
that falls below ``Settings.lost``, when no face has taken it for ``Settings.patience``
frames, or when an older track follows the same person.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from common.messages.geometry import Box2
from services.perception.kernel import (
    HS_BINS,
    Array,
    Feature,
    histogram,
    hue_saturation_bins,
    moments_of,
    state_of,
    target_of,
)
from services.perception.kernel_tracking import KalmanTracker


@dataclass(frozen=True)
class Settings:
    """How a body hangs below a face, and when a track ends.

    Parameters
    ----------
    below : float
        The body's centre, in face heights below the face's centre (a standing person
        is about 5.2 face heights tall, the face at the top).
    width, height : float
        The body's standard deviations across and along, in face widths and heights.
    lost : float
        The least Bhattacharyya coefficient of a track's histogram with its looks.
    same : float
        Two tracks whose centres are nearer than this many of the older one's standard
        deviations follow the same person.
    drift : float
        A track whose centre is further than this many standard deviations from the body
        its face gives is moved back onto that body.
    patience : int
        Frames a track lives without a face (2 s at 15 Hz: a person may turn away).
    max_tracks : int
    """

    below: float = 1.95
    width: float = 0.75
    height: float = 1.2
    lost: float = 0.6
    same: float = 0.5
    drift: float = 1.0
    patience: int = 30
    max_tracks: int = 8


@dataclass
class PersonTrack:
    """One person followed over frames: his id, his filter and his looks."""

    id: int
    tracker: KalmanTracker
    looks: Array
    confidence: float = 1.0
    faceless: int = 0  # frames since a face took the track

    @property
    def state(self) -> Array:
        return self.tracker.x

    def box(self, width: float, height: float) -> Box2:
        """The box of the track's 2σ ellipse within an image of ``width`` × ``height``."""
        theta, V = moments_of(self.tracker.x)
        reach = 2.0 * np.sqrt(np.diag(V))
        u0, v0 = np.clip(theta - reach, 0.0, [width, height])
        u1, v1 = np.clip(theta + reach, 0.0, [width, height])
        return Box2(
            u=round(float(u0), 2),
            v=round(float(v0), 2),
            width=round(float(u1 - u0), 2),
            height=round(float(v1 - v0), 2),
        )


@dataclass
class PersonTracker:
    """The people in view, each a kernel-tracked ellipse started from his face.

    Attributes
    ----------
    tracks_ : list of PersonTrack
        The live tracks, oldest first.
    """

    settings: Settings = field(default_factory=Settings)
    tracks_: list[PersonTrack] = field(default_factory=list)
    _next_id: int = 1

    def update(self, image: NDArray[np.uint8], faces: Sequence[Box2]) -> list[PersonTrack]:
        """One colour image (BGR) and the boxes of the faces found in it: the live tracks.

        Raises ValueError for an image that is not H × W × 3 of at least 8 × 8 pixels.
        """
        if image.ndim != 3 or image.shape[2] != 3 or min(image.shape[:2]) < 8:
            raise ValueError(f"a person tracker needs an H × W × 3 image, found {image.shape}")
        bins = hue_saturation_bins(image)
        for track in self.tracks_:
            track.tracker.predict()
            track.tracker.update([Feature(bins, track.looks)])
            track.confidence = _similarity(bins, track)
            track.faceless += 1
        height, width = image.shape[:2]
        self.tracks_ = [
            t
            for t in self.tracks_
            if t.confidence >= self.settings.lost
            and t.faceless <= self.settings.patience
            and 0 <= t.state[0] < width
            and 0 <= t.state[1] < height
        ]
        self._merge()
        self._anchor(bins, [self._body(face) for face in faces])
        return list(self.tracks_)

    def _body(self, face: Box2) -> Array:
        """The state of the body below a face."""
        s = self.settings
        centre = np.array([face.u + face.width / 2, face.v + face.height / 2])
        body = centre + np.array([0.0, s.below * face.height])
        V = np.diag([(s.width * face.width) ** 2, (s.height * face.height) ** 2])
        return state_of(body, V)

    def _anchor(self, bins: NDArray[np.intp], bodies: list[Array]) -> None:
        """Each body to the track whose centre lies nearest in it (within 2σ), nearest
        first; a drifted track back onto its body; a body no track takes starts one."""
        pairs = sorted(
            (_distance(body, t.state), i, j)
            for i, body in enumerate(bodies)
            for j, t in enumerate(self.tracks_)
        )
        taken_bodies: set[int] = set()
        taken_tracks: set[int] = set()
        for distance, i, j in pairs:
            if distance > 2.0 or i in taken_bodies or j in taken_tracks:
                continue
            taken_bodies.add(i)
            taken_tracks.add(j)
            track = self.tracks_[j]
            track.faceless = 0
            if distance > self.settings.drift:
                track.tracker.x = bodies[i].copy()
                track.tracker.P = track.tracker.Q.copy()
        for i, body in enumerate(bodies):
            if i in taken_bodies or len(self.tracks_) >= self.settings.max_tracks:
                continue
            try:
                looks = target_of(bins, HS_BINS**2, body)
            except ValueError:  # the body lies wholly outside the image
                continue
            self.tracks_.append(PersonTrack(self._next_id, KalmanTracker(body), looks))
            self._next_id += 1

    def _merge(self) -> None:
        """Of two tracks on the same person, the younger ends."""
        kept: list[PersonTrack] = []
        for track in self.tracks_:  # oldest first
            if not any(_distance(older.state, track.state) < self.settings.same for older in kept):
                kept.append(track)
        self.tracks_ = kept


def _distance(region: Array, other: Array) -> float:
    """How far the centre of ``other`` lies from that of ``region``, in the standard
    deviations of ``region`` (the Mahalanobis distance)."""
    theta, V = moments_of(region)
    d = moments_of(other)[0] - theta
    return float(np.sqrt(d @ np.linalg.solve(V, d)))


def _similarity(bins: NDArray[np.intp], track: PersonTrack) -> float:
    """The Bhattacharyya coefficient of the track's histogram with its looks (eq. 6's
    similarity, both summing to one)."""
    r = histogram(bins, HS_BINS**2, track.state)
    total = r.sum()
    return float(np.sum(np.sqrt(r / total * track.looks))) if total > 0 else 0.0
