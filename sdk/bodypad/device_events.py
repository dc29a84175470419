"""Device events (camera connected/lost, player entered/left, tracking acquired/lost) from frame results.

:class:`DeviceEvents` is plain state, no threads: the pad's processing thread
feeds it each frame's camera presence and fit; tests drive it alone.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from bodypad.models.events import (
    BaseEvent, CameraConnectedEvent, CameraLostEvent, PlayerEnteredEvent, PlayerLeftEvent,
    TrackingAcquiredEvent, TrackingLostEvent,
)

__all__ = ["DeviceEvents", "CAMERA_LOST_SETS", "PLAYER_DEBOUNCE_SETS"]

CAMERA_LOST_SETS = 3
"""A camera missing from this many consecutive frame sets is reported lost."""
PLAYER_DEBOUNCE_SETS = 3
"""Player presence must change for this many consecutive sets to be reported."""


class DeviceEvents:
    """Camera, player and tracking events from consecutive frame results (no threads; testable alone)."""

    def __init__(self, camera_names: Sequence[str], *, cameras: bool = True) -> None:
        """``cameras=False``: the backend reports camera events itself (``pop_events``); only track status."""
        self.names = list(camera_names)
        self.cameras = cameras
        self.connected: list[bool | None] = [None] * len(self.names)
        self.missing = [0] * len(self.names)
        self.tracked = False
        self.present = False
        self._presence_run = 0

    def step(self, index: int, t: float, present: Sequence[bool], fit: Any,
             status: Mapping[str, Mapping[str, Any]] | None = None) -> list[BaseEvent]:
        out: list[BaseEvent] = []
        for c, name in enumerate(self.names):
            ok = bool(present[c]) if c < len(present) else False
            if status and name in status and status[name].get("connected") is False:
                ok = False
            if not self.cameras:
                self.connected[c] = bool((status or {}).get(name, {}).get("connected", ok))
                continue
            self.missing[c] = 0 if ok else self.missing[c] + 1
            if ok and self.connected[c] is not True:
                self.connected[c] = True
                out.append(CameraConnectedEvent(t=t, frame=index, camera=name))
            elif not ok and self.connected[c] is not False and self.missing[c] >= CAMERA_LOST_SETS:
                was = self.connected[c]
                self.connected[c] = False
                if was:
                    reason = (status or {}).get(name, {}).get("reason", "") or "no frames"
                    out.append(CameraLostEvent(t=t, frame=index, camera=name, reason=str(reason)))
        state = getattr(fit, "state", "empty") if fit is not None else "empty"
        present_now = state != "empty"
        self._presence_run = self._presence_run + 1 if present_now != self.present else 0
        if self._presence_run >= PLAYER_DEBOUNCE_SETS or (present_now and not self.present and bool(getattr(fit, "tracked", False))):
            self.present, self._presence_run = present_now, 0
            out.append((PlayerEnteredEvent if present_now else PlayerLeftEvent)(t=t, frame=index))
        tracked = bool(fit is not None and fit.tracked)
        if tracked != self.tracked:
            self.tracked = tracked
            out.append(TrackingAcquiredEvent(t=t, frame=index) if tracked
                       else TrackingLostEvent(t=t, frame=index, reason=str(state)))
        return out
