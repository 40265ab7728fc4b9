"""The Object Attention System on the bus: the state machine and what each state does.

Requests come from the supervisor on ``oas/request``; answers and user callbacks go back
on ``oas/result`` and every transition on ``oas/state``.  The :class:`~services.oas.core.Machine`
decides where to go; this node does the work of the state it enters and fires the
outcome as the next trigger (seed Fig. 5):

- ``IA``: ask the scene model for stored views of the object type (known or unknown);
- ``ObjDet``: search those views by NCC in the region of interest;
- ``VisAtt``: the colour attention map the modality converter gives for the verbal colour,
  or GrabCut in front of the hand when no colour separates the object;
- ``ObjAna``: the user's new cue narrows the candidates, or the chosen region becomes an
  object: view, colour, position;
- ``ObjStor``: write it to the scene model, answer once it is committed.

Before it looks, the OAS waits for the pointing gesture the words announce, follows the
ray to the surface it meets and turns the camera there (``sensors/camera/command``), and
then waits for images taken from the new direction; once alert again it turns the camera
back to where it looked before, at the user.  Waits are measured in sensor
time (the stamps of the camera images), so a recording replays the same way; a wall-clock
guard fails a request when no images arrive at all.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from common.arrays import Array
from common.bus import Bus
from common.errors import BusError
from common.imaging import View, view_of
from common.messages.geometry import Vec3
from common.messages.oas import OasRequest, OasResult
from common.messages.perception import Gesture
from common.messages.scene import (
    Convert,
    Converted,
    Hsi,
    HsiRange,
    Match,
    SceneAck,
    SceneObjectBody,
    SceneObjects,
    SceneQuery,
    SceneWrite,
    Symbolic,
    Visual,
)
from common.messages.sensors import CameraCommand, CameraInfo, Image, PointCloud
from services.oas import search, vision
from services.oas.core import InvalidTrigger, Machine, State, Trigger

log = logging.getLogger(__name__)

#: The most stored views one object keeps (the schema's bound).
MAX_VIEWS = 8


@dataclass(frozen=True)
class Settings:
    """How the OAS searches; the defaults suit the simulated room.

    Attributes
    ----------
    gesture_wait : float
        Sensor seconds to wait for the pointing gesture the words announce.
    gesture_recent : float
        A pointing gesture this many seconds before the request still counts.
    turn_wait : float
        Sensor seconds to wait for the head to reach a commanded direction.
    ncc_threshold : float
        Least normalised cross-correlation of a detection.
    roi_size : float
        Width of the region of interest around the pointed-at place, metres.
    looks : int
        The newest images from where the head stands; a candidate must be seen at the
        same place in most of them to count (a passing person's parallax leaves
        artefacts for a frame, and a noisy frame can miss an object).
    no_images : float
        Wall seconds without any camera image after which a request fails.
    query_timeout : float
        Seconds to wait for the scene model.
    """

    gesture_wait: float = 3.0
    gesture_recent: float = 4.0
    turn_wait: float = 3.0
    ncc_threshold: float = 0.75
    roi_size: float = 0.5
    looks: int = 3
    no_images: float = 5.0
    query_timeout: float = 2.0


@dataclass
class Candidate:
    """Something the search found: where in which image, which stored object, where in the
    room; a region of an attention map keeps its own pixels (``box``-sized)."""

    box: vision.Box
    position: np.ndarray
    image: np.ndarray
    object: str | None = None
    score: float = 1.0
    pixels: np.ndarray | None = None


@dataclass
class Search:
    """What the node knows of the request being served, beyond the machine's episode."""

    request: OasRequest
    started: float  # sensor time the request arrived
    templates: list[tuple[str, np.ndarray]] = field(default_factory=list)
    pointing: search.Pointing | None = None
    target: np.ndarray | None = None  # the place the pointing ray meets
    chosen: Candidate | None = None
    looked: bool = False  # the gesture is in and the camera points where it should
    turned: tuple[float, float] | None = None  # the head's commanded pan, tilt
    turn_started: float = 0.0  # sensor time of the command
    returned: tuple[float, float] = (0.0, 0.0)  # where the head looked before: the user
    steady: float = float("-inf")  # sensor time from which the head stands where it looks
    converted: dict[str, Converted] = field(default_factory=dict)  # colour words looked up
    view: np.ndarray | None = None  # the image patch of the object analysed
    colour: Hsi | None = None  # and its colour


class OasNode:
    """The OAS on a bus."""

    def __init__(self, bus: Bus, settings: Settings | None = None) -> None:
        self.bus = bus
        self.settings = settings or Settings()
        self.machine = Machine()
        self.search: Search | None = None
        self.image: Image | None = None
        self.recent: deque[View] = deque(maxlen=self.settings.looks)  # the newest looks
        self.uncalibrated = False  # a calibration came without the camera's pose
        self.cloud: PointCloud | None = None
        self.tof: CameraInfo | None = None
        self.gestures: list[Gesture] = []
        self.waiting: Callable[[], None] | None = None  # a state's work waiting for data
        self.last_image_wall = time.monotonic()
        self.outputs = {
            "result": bus.publisher(bus.own("result"), stream=False),
            "state": bus.publisher(bus.own("state"), stream=False),
        }
        self.head = bus.publisher(bus.key("sensors", "camera", "command"), stream=False)
        bus.subscribe(bus.own("request"), OasRequest, self.on_request, stream=False)
        bus.subscribe(bus.key("sensors", "camera"), Image, self.on_image, stream=True)
        bus.subscribe(bus.key("sensors", "camera", "info"), CameraInfo, self.on_camera, stream=True)
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, self.on_cloud, stream=True)
        bus.subscribe(bus.key("sensors", "tof", "info"), CameraInfo, self.on_tof, stream=True)
        bus.subscribe(
            bus.key("perception", "gesture"), Gesture, self.on_gesture, stream=True, capacity=16
        )
        bus.every(0.25, self.guard)
        search.warm_up()

    # -- inputs --

    @property
    def now(self) -> float:
        """Sensor time: the stamp of the newest camera image (0 before the first)."""
        return self.image.stamp if self.image is not None else 0.0

    def on_request(self, request: OasRequest) -> None:
        try:
            if request.kind == "cancel":
                self._cancel(request)
            elif request.kind == "describe":
                self._describe(request)
            elif self.machine.episode is not None:
                running = self.machine.episode.request.id
                raise InvalidTrigger(f"the OAS is busy with request {running}")
            else:
                self.search = Search(request, self.now)
                self.fire(Trigger.REQUEST, request=request)
        except InvalidTrigger as exc:
            self.bus.report(self.bus.own("request"), "unexpected", str(exc), corr=request.id)

    def _describe(self, request: OasRequest) -> None:
        episode = self.machine.episode
        if self.search is None or episode is None or request.episode != episode.request.id:
            raise InvalidTrigger(f"no request {request.episode} waits for a description")
        said = {k: v for k, v in request.model_dump().items() if v is not None}
        merged = self.search.request.model_copy(
            update={k: said[k] for k in ("object_type", "colour", "owner", "relation") if k in said}
        )
        self.search.request = merged
        self.fire(Trigger.DESCRIPTION)

    def _cancel(self, request: OasRequest) -> None:
        episode = self.machine.episode
        if episode is None or request.episode not in (None, episode.request.id):
            raise InvalidTrigger(f"no request {request.episode} is running")
        self.waiting = None
        self.fire(Trigger.ABORT)

    def on_image(self, image: Image) -> None:
        self.image = image
        self.last_image_wall = time.monotonic()
        self._resume()

    def on_camera(self, info: CameraInfo) -> None:
        # an image goes with the calibration of its own stamp (published just after it):
        # the head may be turning
        image, cloud, tof = self.image, self.cloud, self.tof
        if image is None or cloud is None or tof is None or image.stamp != info.stamp:
            return
        view = view_of(image, info, cloud, tof)
        self.uncalibrated = view is None
        if view is not None:
            self.recent.append(view)
        self._resume()

    def on_cloud(self, cloud: PointCloud) -> None:
        self.cloud = cloud

    def on_tof(self, info: CameraInfo) -> None:
        self.tof = info

    def on_gesture(self, gesture: Gesture) -> None:
        if gesture.kind == "pointing" and gesture.origin and gesture.direction:
            self.gestures = [*self.gestures[-31:], gesture]
            self._resume()

    def guard(self) -> None:
        """Fail a request whose work waits for camera images that do not come."""
        if self.waiting is None:
            return
        if time.monotonic() - self.last_image_wall > self.settings.no_images:
            self.waiting = None
            self._fail("I cannot see anything: no camera images arrive")

    def _resume(self) -> None:
        if self.waiting is not None:
            work, self.waiting = self.waiting, None
            work()

    # -- the machine --

    def fire(self, trigger: Trigger, **data: object) -> None:
        for topic, message in self.machine.fire(trigger, self.now, **data):
            self.outputs[topic].put(message)
        log.info("%s → %s", trigger.value, self.machine.state.value)
        if self.machine.state is State.OBJ_ALERT:
            if self.search is not None and self.search.turned is not None:
                self._turn(*self.search.returned)  # look back at the user
            self.search = None
        self._enter(self.machine.state)

    def _turn(self, pan: float, tilt: float) -> None:
        command = CameraCommand(stamp=self.now, id=self.bus.request_id(), pan=pan, tilt=tilt)
        self.head.put(command)
        log.info("turning the camera to pan %.3f, tilt %.3f", pan, tilt)

    def _enter(self, state: State) -> None:
        work = {
            State.IA: self._analyse_input,
            State.OBJ_DET: self._detect,
            State.VIS_ATT: self._attend,
            State.OBJ_ANA: self._analyse,
            State.OBJ_STOR: self._store,
        }.get(state)
        if work is not None:
            try:
                work()
            except BusError as exc:
                self._fail(f"the scene model does not answer: {exc}")

    def _fail(self, reason: str) -> None:
        log.warning("request failed: %s", reason)
        episode = self.machine.episode
        if episode is None:
            return
        self.outputs["result"].put(
            OasResult(stamp=self.now, corr=episode.request.id, outcome="failed", reason=reason)
        )
        self.waiting = None
        self.fire(Trigger.ABORT)

    # -- IA: known or unknown --

    def _analyse_input(self) -> None:
        assert self.search is not None
        request = self.search.request
        known: list[SceneObjectBody] = []
        if request.object_type is not None:
            match = Match(type=request.object_type, colour=request.colour)
            known = [
                o
                for o in self._query(
                    SceneQuery(stamp=self.now, id=self.bus.request_id(), match=match)
                )
                if o.visual and o.visual.views
            ]
        self.search.templates = [
            (o.id, view.to_numpy()) for o in known for view in (o.visual.views if o.visual else [])
        ]
        self.fire(Trigger.KNOWN if self.search.templates else Trigger.UNKNOWN)

    # -- looking: the gesture, the head, a fresh image --

    def _look(self, work: Callable[[View], list[Candidate] | None]) -> None:
        """Run ``work`` on views once the gesture is in and the head points there, and
        decide on the candidates that every one of ``Settings.looks`` images shows."""
        s = self.search
        assert s is not None

        def again() -> None:
            self._look(work)

        if self.uncalibrated:
            self._fail("the camera calibration does not say where the cameras are (no pose)")
            return
        if not self.recent:
            self.waiting = again  # no image with its calibration and a cloud yet
            return
        if not s.looked:
            if s.request.cue == "gesture" and s.pointing is None:
                s.pointing = self._pointing(s.started)
                if s.pointing is None and self.now < s.started + self.settings.gesture_wait:
                    self.waiting = again
                    return
                if s.pointing is not None:
                    s.target = search.pointed_at(s.pointing, self._view().points)
            view = self._view()
            if s.target is not None and not view.sees(s.target, margin=0.2):
                if s.turned is None:
                    s.turned = search.look_at(view.pose[:3, 3], s.target)
                    s.returned = (view.pan, view.tilt)
                    self._turn(*s.turned)
                    s.turn_started = self.now
                    self.waiting = again
                    return
                reached = abs(view.pan - s.turned[0]) < 0.01 and abs(view.tilt - s.turned[1]) < 0.01
                if not reached and self.now - s.turn_started < self.settings.turn_wait:
                    self.waiting = again
                    return
                if not reached:
                    log.warning(
                        "the camera did not reach pan %.3f, tilt %.3f (at %.3f, %.3f)",
                        *s.turned,
                        view.pan,
                        view.tilt,
                    )
                s.steady = view.stamp  # the looks before were taken on the way
            s.looked = True
        now = self._view()
        views = [
            v for v in self.recent if v.stamp >= s.steady and (v.pan, v.tilt) == (now.pan, now.tilt)
        ]
        if len(views) < self.settings.looks:
            self.waiting = again  # the head moved: wait for enough images from where it is
            return
        looks: list[list[Candidate]] = []
        for view in reversed(views):  # the newest first: older ones only when these disagree
            found = work(view)
            if found is None:
                return  # the work fired a trigger of its own
            looks.insert(0, found)
            if search.settled([[c.position for c in look] for look in looks], len(views)):
                break
        log.info(
            "candidates in the last %d images: %s",
            len(looks),
            " / ".join(" ".join(_where(c.position) for c in look) or "-" for look in looks),
        )
        stable = search.persistent([[c.position for c in look] for look in looks])
        self._decide(now, [looks[look][i] for look, i in stable])

    def _pointing(self, since: float) -> search.Pointing | None:
        recent = [g for g in self.gestures if g.stamp >= since - self.settings.gesture_recent]
        if not recent:
            return None
        g = recent[-1]
        assert g.origin is not None and g.direction is not None
        d = g.direction.to_numpy()
        return search.Pointing(g.origin.to_numpy(), d / np.linalg.norm(d))

    def _view(self) -> View:
        """The newest look (there is one once :meth:`_look` went past its first check)."""
        return self.recent[-1]

    def _roi(self, view: View) -> vision.Box | None:
        s = self.search
        assert s is not None
        if s.target is None:
            return None
        return search.roi_around(view, s.target, self.settings.roi_size)

    def _decide(self, view: View, candidates: list[Candidate]) -> None:
        """Fire found, ambiguous or not found for the candidates that remain."""
        s = self.search
        assert s is not None
        keep = search.choose(
            [c.position for c in candidates], view, relation=s.request.relation, target=s.target
        )
        if len(keep) == 1:
            s.chosen = candidates[keep[0]]
            self.fire(Trigger.FOUND, **({"object": s.chosen.object} if s.chosen.object else {}))
        elif len(keep) > 1:
            self.fire(Trigger.AMBIGUOUS, reason=f"I see {len(keep)} {_plural(s.request)}")
        else:
            self.fire(Trigger.NOT_FOUND)

    # -- ObjDet: a known type, by its stored views --

    def _detect(self) -> None:
        self._look(self._detect_in)

    def _detect_in(self, view: View) -> list[Candidate]:
        s = self.search
        assert s is not None
        roi = self._roi(view)
        found: list[Candidate] = []
        for object_id, template in s.templates:
            for match in vision.find_template(
                view.image, template, roi, self.settings.ncc_threshold
            ):
                same = next((c for c in found if _overlap(c.box, match.box) > 0.3), None)
                if same is not None:
                    if match.score > same.score:
                        same.object, same.score, same.box = object_id, match.score, match.box
                    continue
                measured = search.measure(view, match.box)
                if search.plausible(measured, view.pose[:3, 3]):
                    assert measured is not None
                    found.append(
                        Candidate(match.box, measured.position, view.image, object_id, match.score)
                    )
        return found

    # -- VisAtt: an unknown object, by colour --

    def _attend(self) -> None:
        self._look(self._attend_in)

    def _attend_in(self, view: View) -> list[Candidate] | None:
        s = self.search
        assert s is not None
        roi = self._roi(view)
        colours: HsiRange | None = None
        if s.request.colour is not None:
            if s.request.colour not in s.converted:
                s.converted[s.request.colour] = self._convert(s.request.colour)
            converted = s.converted[s.request.colour]
            if converted.outcome == "found" and converted.range is not None:
                colours = converted.range
            elif converted.outcome == "unknown":
                self.fire(
                    Trigger.INSUFFICIENT,
                    reason=f"I do not know the colour {s.request.colour}; what does it look like?",
                )
                return None
        if colours is None and roi is None:
            what = "What colour is it?" if s.request.colour is None else "Can you show it to me?"
            self.fire(Trigger.INSUFFICIENT, reason=what)
            return None
        if colours is None:  # a many-coloured (or colourless) object in front of the hand
            assert roi is not None
            mask = vision.segment(view.image, roi)
        else:
            mask = vision.attention_map(view.image, colours, roi)
        found = []
        for region in vision.regions(mask):
            measured = search.measure(view, region.box, mask)
            if search.plausible(measured, view.pose[:3, 3]):
                assert measured is not None
                found.append(
                    Candidate(region.box, measured.position, view.image, pixels=region.pixels)
                )
        return found

    # -- ObjAna: the user's cue, or what the chosen region is --

    def _analyse(self) -> None:
        s = self.search
        episode = self.machine.episode
        assert s is not None and episode is not None
        if episode.path == "attend":  # the region found becomes an object: view and colour
            chosen = s.chosen
            assert chosen is not None and chosen.pixels is not None
            height, width = chosen.image.shape[:2]
            box, pad = chosen.box, 3
            padded = vision.Box(
                box.u - pad, box.v - pad, box.width + 2 * pad, box.height + 2 * pad
            ).clipped(width, height)
            s.view = np.ascontiguousarray(padded.crop(chosen.image))
            # its colour is that of its own pixels: those of the named colour, or those
            # GrabCut separated in front of the hand
            s.colour = vision.dominant_hsi(box.crop(chosen.image), chosen.pixels)
        # on the detection path the user's new cue narrows the search that follows
        self.fire(Trigger.ANALYSED)

    # -- ObjStor --

    def _store(self) -> None:
        """Write what was learned: a new object, or the new place of a known one."""
        s = self.search
        assert s is not None and s.chosen is not None
        request, chosen = s.request, s.chosen
        stored = self._stored(chosen.object)
        views = list(stored.visual.views) if stored and stored.visual else []
        if s.view is not None:
            views = [*views, Array.from_numpy(s.view)][-MAX_VIEWS:]
        before = stored.symbolic if stored else Symbolic()
        body = SceneObjectBody(
            id=stored.id if stored else "new",
            type=request.object_type or (stored.type if stored else "thing"),
            owner=request.owner or (stored.owner if stored else None),
            name=stored.name if stored else None,
            created=stored.created if stored else 0.0,
            updated=0.0,
            symbolic=Symbolic(
                colour=request.colour or before.colour, relation=before.relation, shape=before.shape
            ),
            visual=Visual(
                frame="world",
                hsi=s.colour or (stored.visual.hsi if stored and stored.visual else None),
                position=Vec3.of(chosen.position),
                views=views,
            ),
        )
        write = SceneWrite(
            stamp=self.now,
            id=self.bus.request_id(),
            op="update" if stored else "insert",
            object_id=stored.id if stored else None,
            object=body,
        )
        ack = self.bus.query(
            self.bus.key("scene_model", "write"),
            write,
            SceneAck,
            timeout=self.settings.query_timeout,
        )[0]
        assert isinstance(ack, SceneAck)
        if ack.outcome != "committed" or ack.object_id is None:
            self._fail(f"the scene model refused the object: {ack.reason}")
            return
        self.fire(Trigger.STORED, object=ack.object_id, position=Vec3.of(chosen.position))

    # -- the scene model --

    def _query(self, query: SceneQuery) -> list[SceneObjectBody]:
        answer = self.bus.query(
            self.bus.key("scene_model", "query"),
            query,
            SceneObjects,
            timeout=self.settings.query_timeout,
        )[0]
        assert isinstance(answer, SceneObjects)
        return list(answer.objects)

    def _stored(self, object_id: str | None) -> SceneObjectBody | None:
        if object_id is None:
            return None
        found = self._query(
            SceneQuery(stamp=self.now, id=self.bus.request_id(), xpath=f"/*[@id='{object_id}']")
        )
        return found[0] if found else None

    def _convert(self, colour: str) -> Converted:
        request = Convert(
            stamp=self.now,
            id=self.bus.request_id(),
            predicate="colour",
            symbolic=colour,
            want="visual",
        )
        answer = self.bus.query(
            self.bus.key("scene_model", "convert"),
            request,
            Converted,
            timeout=self.settings.query_timeout,
        )[0]
        assert isinstance(answer, Converted)
        return answer


def _overlap(a: vision.Box, b: vision.Box) -> float:
    """Intersection over union of two boxes."""
    u0, v0 = max(a.u, b.u), max(a.v, b.v)
    u1, v1 = min(a.u + a.width, b.u + b.width), min(a.v + a.height, b.v + b.height)
    inter = max(u1 - u0, 0) * max(v1 - v0, 0)
    union = a.width * a.height + b.width * b.height - inter
    return inter / union if union else 0.0


def _where(position: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.2f}" for x in position) + ")"


def _plural(request: OasRequest) -> str:
    what = " ".join(w for w in (request.colour, request.object_type) if w) or "object"
    return what + ("es" if what.endswith(("s", "x")) else "s")
