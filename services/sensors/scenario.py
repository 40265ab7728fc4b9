"""Scenarios: what happens in the simulated world, as data (TOML files in deploy/scenarios/).

A scenario names a room, a table with objects, one or two people with their bodies and
clothes and a script of activities each performs one after the other, the lighting over
time and the robot's sensors.  The models check every field and say which one is wrong;
:func:`parse_scenario` turns any mistake into a :class:`~common.errors.ConfigError`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from common.body import AGE_CLASSES, AgeClass
from common.errors import ConfigError
from services.sensors.motions import ACTIVITIES

#: Named colours, linear RGB in [0, 1].
COLOURS: dict[str, tuple[float, float, float]] = {
    "red": (0.75, 0.08, 0.07),
    "green": (0.10, 0.55, 0.15),
    "blue": (0.08, 0.22, 0.75),
    "yellow": (0.85, 0.75, 0.08),
    "orange": (0.90, 0.42, 0.05),
    "purple": (0.42, 0.12, 0.55),
    "white": (0.88, 0.88, 0.86),
    "black": (0.06, 0.06, 0.07),
    "grey": (0.45, 0.45, 0.47),
    "brown": (0.38, 0.22, 0.10),
    "beige": (0.80, 0.70, 0.55),
    "navy": (0.07, 0.10, 0.32),
    "denim": (0.18, 0.27, 0.45),
    "skin_light": (0.92, 0.70, 0.58),
    "skin_medium": (0.78, 0.55, 0.40),
    "skin_dark": (0.45, 0.30, 0.20),
    "hair_dark": (0.10, 0.07, 0.05),
    "hair_blond": (0.75, 0.60, 0.32),
}

ObjectType = Literal["cup", "mug", "ball", "bottle", "box"]
Colour = Annotated[str, Field(pattern="^[a-z_]+$")]
XY = tuple[float, float]
XYZ = tuple[float, float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _known_colour(value: str, what: str) -> None:
    if value not in COLOURS:
        raise ValueError(f"{what} {value!r} is not one of {', '.join(sorted(COLOURS))}")


class Step(_Strict):
    """One activity of a person's script.

    ``to`` is where a walk goes; ``target`` the object a pointing arm aims at; ``duration``
    how long pointing or idling holds; ``cycles`` fixes the repetitions (drawn otherwise);
    ``say`` what the person says meanwhile (audio); ``face`` turns the person towards the
    robot (``robot``) or an object id before the step.
    """

    activity: str
    duration: float = Field(default=2.0, gt=0, le=600)
    cycles: int | None = Field(default=None, ge=1, le=50)
    to: XY | None = None
    target: str | None = None
    say: str | None = Field(default=None, max_length=200)
    face: str | None = None

    @model_validator(mode="after")
    def _check(self) -> Step:
        if self.activity not in ACTIVITIES:
            raise ValueError(f"activity {self.activity!r} is not one of {', '.join(ACTIVITIES)}")
        if self.activity == "point" and self.target is None:
            raise ValueError("a point step needs a target object")
        if self.to is not None and self.activity != "walk":
            raise ValueError(f"only a walk goes somewhere; {self.activity} has 'to'")
        return self


class PersonSpec(_Strict):
    """One person: body, manner, looks, voice and script."""

    id: int = Field(ge=1, le=99)
    name: str = Field(pattern="^[A-Za-z][A-Za-z0-9_-]*$")
    stature: float = Field(ge=0.5, le=2.05)
    age_class: AgeClass = "adult"
    build: float = Field(default=1.0, ge=0.8, le=1.25)
    speed: float = Field(default=1.0, ge=0.6, le=1.6)
    amplitude: float = Field(default=1.0, ge=0.6, le=1.4)
    handedness: float = Field(default=0.1, ge=0.0, le=0.5)
    noise: float = Field(default=0.03, ge=0.0, le=0.2)
    voice: float = Field(default=140.0, ge=60.0, le=400.0, description="pitch, Hz")
    skin: Colour = "skin_light"
    hair: Colour = "hair_dark"
    shirt: Colour = "blue"
    trousers: Colour = "denim"
    start: XY
    heading: float | Literal["robot"] = "robot"
    enter: float = Field(default=0.0, ge=0.0, description="seconds before the script starts")
    script: list[Step] = Field(min_length=1, max_length=100)

    @model_validator(mode="after")
    def _check(self) -> PersonSpec:
        low, high = AGE_CLASSES[self.age_class].stature
        if not low <= self.stature <= high:
            raise ValueError(
                f"stature {self.stature} m is outside the {self.age_class} range [{low}, {high}]"
            )
        for what in ("skin", "hair", "shirt", "trousers"):
            _known_colour(getattr(self, what), what)
        return self


class ObjectSpec(_Strict):
    """An object on the table (``position`` x, y; z is the table top) or on the floor."""

    id: str = Field(pattern="^[a-z][a-z0-9_-]*$")
    type: ObjectType
    colour: Colour
    position: XY
    on: Literal["table", "floor"] = "table"
    owner: str | None = None

    @model_validator(mode="after")
    def _check(self) -> ObjectSpec:
        _known_colour(self.colour, "colour")
        return self


class TableSpec(_Strict):
    centre: XY = (2.2, 0.7)
    size: XY = (0.8, 1.4)
    height: float = Field(default=0.74, gt=0.2, le=1.2)


class ChairSpec(_Strict):
    """A chair; ``heading`` (degrees) turns its front from +y (0) towards -x (90)."""

    centre: XY
    heading: float = 0.0
    seat: float = Field(default=0.45, gt=0.1, le=0.8)


class RoomSpec(_Strict):
    """The room: a box around the robot (at the origin, looking along +x)."""

    x: XY = (-1.0, 5.5)
    y: XY = (-3.0, 3.0)
    height: float = Field(default=2.6, gt=1.8, le=5.0)
    clutter: int = Field(default=40, ge=0, le=400, description="posters and shelves")


class TofSpec(_Strict):
    """The time-of-flight camera, fixed on the robot."""

    rate: float = Field(default=15.0, gt=0, le=60)
    width: int = Field(default=160, ge=8, le=640)
    height: int = Field(default=124, ge=8, le=480)
    hfov: float = Field(default=47.5, gt=10, lt=120, description="degrees")
    position: XYZ = (0.05, 0.0, 1.05)
    min_range: float = Field(default=0.5, gt=0)
    max_range: float = Field(default=7.5, gt=0)
    noise: float = Field(default=0.01, ge=0, le=0.2, description="metres at 1 m")


class CameraSpec(_Strict):
    """The colour camera on the pan-tilt head."""

    rate: float = Field(default=15.0, gt=0, le=60)
    width: int = Field(default=320, ge=8, le=1280)
    height: int = Field(default=240, ge=8, le=960)
    hfov: float = Field(default=50.0, gt=10, lt=120, description="degrees")
    position: XYZ = (0.05, 0.0, 1.40)
    pan: float = 0.0
    tilt: float = Field(default=-0.05, ge=-1.5, le=1.5)
    max_speed: float = Field(default=2.0, gt=0, le=20, description="rad/s")
    noise: float = Field(default=2.0, ge=0, le=30, description="grey levels")


class AudioSpec(_Strict):
    """Two microphones left and right on the robot."""

    rate: int = Field(default=16000, ge=8000, le=96000)
    chunk: float = Field(default=0.1, gt=0.005, le=1.0, description="seconds per document")
    spacing: float = Field(default=0.3, gt=0.02, le=1.0, description="metres")
    height: float = Field(default=1.2, gt=0.0, le=2.0)
    noise: float = Field(default=0.003, ge=0, le=0.2)


class Scenario(_Strict):
    """Everything the simulated world needs; see deploy/scenarios/default.toml."""

    name: str = Field(pattern="^[A-Za-z0-9_.-]+$")
    seed: int = Field(ge=0)
    duration: float | None = Field(default=None, gt=0, description="seconds; default: script")
    loop: bool = False
    lighting: list[tuple[float, float]] = [(0.0, 1.0)]
    room: RoomSpec = RoomSpec()
    table: TableSpec | None = TableSpec()
    chairs: list[ChairSpec] = []
    objects: list[ObjectSpec] = Field(default=[], max_length=64)
    people: list[PersonSpec] = Field(default=[], max_length=4)
    tof: TofSpec = TofSpec()
    camera: CameraSpec = CameraSpec()
    audio: AudioSpec = AudioSpec()

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        ids = [o.id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise ValueError("object ids must be unique")
        if any(o.on == "table" for o in self.objects) and self.table is None:
            raise ValueError("objects stand on the table, but there is no table")
        if len({p.id for p in self.people}) != len(self.people):
            raise ValueError("person ids must be unique")
        known = set(ids)
        for person in self.people:
            for step in person.script:
                for ref in (step.target, step.face):
                    if ref is not None and ref != "robot" and ref not in known:
                        raise ValueError(f"person {person.name}: no object {ref!r}")
        times = [t for t, _ in self.lighting]
        if times != sorted(times) or any(not 0.0 <= v <= 3.0 for _, v in self.lighting):
            raise ValueError("lighting is [time, intensity] pairs, times rising, intensity 0-3")
        return self


def parse_scenario(data: dict[str, Any], origin: str = "scenario") -> Scenario:
    """Validate a scenario read from TOML; mistakes raise ``ConfigError`` naming the field."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in err['loc']) or 'scenario'}: {err['msg']}"
            for err in exc.errors()
        )
        raise ConfigError(f"{origin}: {problems}") from None
