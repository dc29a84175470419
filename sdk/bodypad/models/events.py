"""Events a pad emits: frozen, typed, timestamped, with the frame index.

Every event has ``type`` (a string discriminator), ``t`` (seconds; the
source's clock) and ``frame`` (0-based frame index, -1 when not tied to a
frame). :data:`Event` is the union, and :data:`EventAdapter` validates any
event from a dict (e.g. a line of a track file).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, TypeAdapter

from bodypad.models.base import FrozenModel
from bodypad.models.pose import Pose

__all__ = [
    "BaseEvent", "CommandEvent", "PoseChangedEvent", "PlayerEnteredEvent", "PlayerLeftEvent",
    "TrackingAcquiredEvent", "TrackingLostEvent", "CameraConnectedEvent", "CameraLostEvent",
    "FramesDroppedEvent", "EventsOverflowEvent", "PluginDisabledEvent", "Event", "EventAdapter",
]


class BaseEvent(FrozenModel):
    t: float = Field(description="Time of the frame (or of the occurrence), seconds.")
    frame: int = Field(default=-1, ge=-1, description="0-based frame index, -1 if not tied to a frame.")


class CommandEvent(BaseEvent):
    """A command fired by a grammar (e.g. "yes", "exit")."""

    type: Literal["command"] = "command"
    name: str = Field(pattern=r"^[a-z0-9]+(-[a-z0-9]+)*$", description="Lowercase kebab-case command name.")
    confidence: float = Field(default=1.0, ge=0, le=1, description="Confidence in [0, 1].")
    pose: Pose | None = Field(default=None, description="The pose that fired it, if a pose command.")
    grammar: str = Field(default="", description="Name of the grammar that fired it.")


class PoseChangedEvent(BaseEvent):
    type: Literal["pose_changed"] = "pose_changed"
    pose: Pose
    previous: Pose | None = None


class PlayerEnteredEvent(BaseEvent):
    type: Literal["player_entered"] = "player_entered"


class PlayerLeftEvent(BaseEvent):
    type: Literal["player_left"] = "player_left"


class TrackingAcquiredEvent(BaseEvent):
    type: Literal["tracking_acquired"] = "tracking_acquired"


class TrackingLostEvent(BaseEvent):
    type: Literal["tracking_lost"] = "tracking_lost"
    reason: str = ""


class CameraConnectedEvent(BaseEvent):
    type: Literal["camera_connected"] = "camera_connected"
    camera: str


class CameraLostEvent(BaseEvent):
    type: Literal["camera_lost"] = "camera_lost"
    camera: str
    reason: str = ""


class FramesDroppedEvent(BaseEvent):
    type: Literal["frames_dropped"] = "frames_dropped"
    count: int = Field(ge=1)
    reason: str = Field(default="", description="e.g. 'stale', 'late', 'duplicate', 'incomplete'.")


class EventsOverflowEvent(BaseEvent):
    """The event queue was full: ``count`` older events were discarded since the last poll."""

    type: Literal["events_overflow"] = "events_overflow"
    count: int = Field(ge=1)


class PluginDisabledEvent(BaseEvent):
    type: Literal["plugin_disabled"] = "plugin_disabled"
    plugin: str
    hook: str
    error: str


Event = Annotated[
    Union[
        CommandEvent, PoseChangedEvent, PlayerEnteredEvent, PlayerLeftEvent,
        TrackingAcquiredEvent, TrackingLostEvent, CameraConnectedEvent, CameraLostEvent,
        FramesDroppedEvent, EventsOverflowEvent, PluginDisabledEvent,
    ],
    Field(discriminator="type"),
]
EventAdapter: TypeAdapter[Event] = TypeAdapter(Event)
