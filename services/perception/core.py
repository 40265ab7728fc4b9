"""Deictic gesture recognition, frame by frame (seed Fig. 2, lines 7374–7550).

Skin-colour segmentation finds the face, with its gaze class, and the hands
(:mod:`.skin`); the Viola–Jones detector (:mod:`.faces`) adds the frontal faces the skin
does not show (another person's, or one whose skin the skin band misses); each hand is
tracked by a constant-acceleration Kalman filter (:mod:`.hands`); the trajectory of each
track — its speed and change of direction per frame — goes to a condensation-based
trajectory recogniser (:mod:`.pointing`), whose context area holds the known objects as
the image shows them. A recognised pointing gesture is held while the hand stays where it
stopped; :class:`Perception` reports it with the hand's image position, the pointing
direction in the image and, lifted by the time-of-flight points, the hand's position and
the pointing ray in the world (from the head through the hand), and the object pointed at
when one is known.

A hand counts as pointing only when it is raised (above three face heights below the
face): a hand lowered back to rest draws the same speed profile as one raised to point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from common.imaging import Box, Image, View
from common.messages.geometry import Box2, Point2, Vec3
from common.messages.perception import FaceEntry, Gaze, Gesture, HandEntry, Target
from services.perception.faces import FaceDetector
from services.perception.hands import HandTracker
from services.perception.pointing import Recognition, TrajectoryRecognizer
from services.perception.skin import Blob, SkinSegmenter, face_and_hands, gaze_of

Vector = NDArray[np.float64]

#: Pixels a tracked hand may be from its prediction and still take a blob.
GATE = 40.0
#: Frames a track lives without a blob.
MISSES = 5
#: Speed (pixels per frame) under which a hand counts as held still.
STILL = 2.0
#: Frames per second the trajectory models are drawn at (the camera's rate).
FRAME_RATE = 15.0
#: Frames between searches of the whole image for frontal faces (costly: bench/gaze.py); in
#: between, the detector looks only around the frontal faces of the frame before.
FACE_SEARCH_EVERY = 15


@dataclass
class Track:
    """One hand over time."""

    id: int
    tracker: HandTracker
    recognizer: TrajectoryRecognizer
    blob: Blob
    last: tuple[float, float]
    heading: float | None = None  # direction of its last motion, radians
    pointing: Recognition | None = None  # the gesture it holds


@dataclass
class Seen:
    """What one frame shows: the face, the hands and the gesture, and its skin map."""

    faces: list[FaceEntry]
    hands: list[HandEntry]
    gesture: Gesture
    skin: NDArray[np.bool_]


@dataclass
class Perception:
    """Faces, hands and pointing gestures of the person in front of the robot.

    Parameters
    ----------
    segmenter : SkinSegmenter
    detector : FaceDetector
        The frontal faces (OpenCV's trained cascade, loaded with the detector).
    seed : int
        Seeds every track's recogniser (track k gets ``seed + k``).
    """

    segmenter: SkinSegmenter = field(default_factory=SkinSegmenter)
    detector: FaceDetector = field(default_factory=FaceDetector)
    seed: int = 0
    tracks: list[Track] = field(default_factory=list)
    stamp: float | None = None
    _next_id: int = 1
    _frontal: list[Box] = field(default_factory=list)
    _frames: int = 0

    def update(
        self,
        stamp: float,
        image: Image,
        view: View | None = None,
        objects: list[tuple[str, Vector]] | None = None,
    ) -> Seen:
        """One colour image (and the look it was taken with, for 3D); ``objects`` are the
        known objects and their world positions, for the context area."""
        dt = 1.0 / FRAME_RATE if self.stamp is None or stamp <= self.stamp else stamp - self.stamp
        self.stamp = stamp
        skin = self.segmenter.transform(image)
        face, hands = face_and_hands(self.segmenter.blobs_of(skin))
        self._follow(hands, dt)
        known = _in_image(objects or [], view)
        gesture = Gesture(stamp=stamp, frame="world", kind="none", confidence=0.0, person=0)
        for track in self.tracks:
            if self._trajectory(track, face, known, dt * FRAME_RATE) is not None:
                gesture = self._gesture(stamp, track, face, view)
        faces = [_face(face.box, gaze_of(skin, face), view)] if face is not None else []
        faces += [_face(box, "toward", view) for box in self._frontal_faces(image)
                  if face is None or not box.holds(*face.centre)]  # fmt: skip
        hands_seen = [_hand(t, face, view) for t in self.tracks if t.tracker.missed == 0]
        return Seen(faces, hands_seen, gesture, skin)

    def _frontal_faces(self, image: Image) -> list[Box]:
        """The Viola–Jones faces: of the whole image every :data:`FACE_SEARCH_EVERY`
        frames, else around those of the frame before."""
        whole = self._frames % FACE_SEARCH_EVERY == 0
        self._frames += 1
        self._frontal = self.detector.detect(image, None if whole else self._frontal)
        return self._frontal

    def _follow(self, blobs: list[Blob], dt: float) -> None:
        """Predict every track, give each the nearest blob in its gate, start new ones."""
        for track in self.tracks:
            track.tracker.predict(dt)
        free = list(blobs)
        pairs = sorted(
            (
                (float(np.hypot(*np.subtract(b.centre, t.tracker.position))), i, j)
                for i, t in enumerate(self.tracks)
                for j, b in enumerate(free)
            ),
        )
        taken_t, taken_b = set(), set()
        for distance, i, j in pairs:
            if distance > GATE or i in taken_t or j in taken_b:
                continue
            taken_t.add(i)
            taken_b.add(j)
            self.tracks[i].tracker.update(free[j].centre)
            self.tracks[i].blob = free[j]
        for i, track in enumerate(self.tracks):
            if i not in taken_t:
                track.tracker.update(None)
        self.tracks = [t for t in self.tracks if t.tracker.missed <= MISSES]
        for j, blob in enumerate(free):
            if j not in taken_b and len(self.tracks) < 2:
                recognizer = TrajectoryRecognizer(seed=self.seed + self._next_id)
                tracker = HandTracker(blob.centre)
                self.tracks.append(Track(self._next_id, tracker, recognizer, blob, blob.centre))
                self._next_id += 1

    def _trajectory(
        self,
        track: Track,
        face: Blob | None,
        known: list[tuple[str, tuple[float, float]]],
        frames: float,
    ) -> Recognition | None:
        """Feed the track's last step (over ``frames`` model frames) to its recogniser;
        hold or release its gesture."""
        position = track.tracker.position
        step = np.subtract(position, track.last)
        track.last = position
        speed = float(np.hypot(*step)) / frames
        turn = 0.0
        if speed > 1.0:
            heading = float(np.arctan2(step[1], step[0]))
            if track.heading is not None:
                turn = float(np.angle(np.exp(1j * (heading - track.heading))))
            track.heading = heading
        direction = _direction(face, position)
        found = track.recognizer.update(speed, turn, position, direction, known, frames)
        if speed > STILL:
            track.pointing = None
        if found is not None and found.model == "pointing" and _raised(face, position):
            track.pointing = found
        return track.pointing

    def _gesture(self, stamp: float, track: Track, face: Blob | None, view: View | None) -> Gesture:
        assert track.pointing is not None
        u, v = track.tracker.position
        angle = _direction(face, (u, v))
        origin = direction = None
        if view is not None and face is not None:
            hand = view.position_of(track.blob.box)
            head = view.position_of(face.box)
            if hand is not None and head is not None and np.linalg.norm(hand - head) > 0.1:
                origin = Vec3.of(hand)
                direction = Vec3.of((hand - head) / np.linalg.norm(hand - head))
        targets = []
        if track.pointing.object is not None:
            targets = [
                Target(
                    object=track.pointing.object,
                    probability=min(track.pointing.object_probability, 1.0),
                )
            ]
        return Gesture(
            stamp=stamp,
            frame="world",
            kind="pointing",
            confidence=min(track.pointing.probability, 1.0),
            person=0,
            origin=origin,
            direction=direction,
            image_position=Point2(u=u, v=v),
            image_direction=angle,
            targets=targets,
        )


def _direction(face: Blob | None, hand: tuple[float, float]) -> float | None:
    """The image angle of the line from the face through the hand, radians."""
    if face is None:
        return None
    du, dv = hand[0] - face.centre[0], hand[1] - face.centre[1]
    return float(np.arctan2(dv, du)) if (du or dv) else None


def _raised(face: Blob | None, hand: tuple[float, float]) -> bool:
    return face is not None and hand[1] <= face.box.v + 3 * face.box.height


def _in_image(
    objects: list[tuple[str, Vector]], view: View | None
) -> list[tuple[str, tuple[float, float]]]:
    if view is None:
        return []
    out = []
    for object_id, position in objects:
        if view.sees(position):
            u, v, _ = view.project(position)
            out.append((object_id, (u, v)))
    return out


def _box2(box: Box) -> Box2:
    return Box2(u=box.u, v=box.v, width=box.width, height=box.height)


def _in_camera(view: View | None, box: Box) -> Vec3 | None:
    """Where the blob in ``box`` is, in the colour camera's optical frame (the frame of
    the Face and Hand documents), metres."""
    position = view.position_of(box) if view is not None else None
    if view is None or position is None:
        return None
    to_camera = np.linalg.inv(view.pose)
    return Vec3.of(to_camera[:3, :3] @ position + to_camera[:3, 3])


def _face(box: Box, gaze: Gaze, view: View | None) -> FaceEntry:
    return FaceEntry(id=0, confidence=1.0, gaze=gaze, box=_box2(box),
                     position=_in_camera(view, box))  # fmt: skip


def _hand(track: Track, face: Blob | None, view: View | None) -> HandEntry:
    u, v = track.tracker.position
    side = "unknown" if face is None else ("right" if u < face.centre[0] else "left")
    return HandEntry(
        id=track.id,
        side=side,
        confidence=1.0,
        posture="point" if track.pointing is not None else None,
        box=_box2(track.blob.box),
        centre=Point2(u=u, v=v),
        position=_in_camera(view, track.blob.box),
    )
