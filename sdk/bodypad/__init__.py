"""bodypad: your body is the game controller.

Several calibrated cameras watch a play area; bodypad cuts out the player's
silhouettes, carves them into a voxel visual hull, fits an articulated body
model, reads the pose as commands and delivers them as events, like a gamepad.

The public API is what ``__all__`` lists; everything else may change.
"""

from __future__ import annotations

from bodypad.camera import Camera, CameraGroup
from bodypad.errors import (
    BodypadError,
    BodypadInputError,
    ConfigError,
    DeviceClosedError,
    GrammarError,
    MotionError,
    PluginError,
    ResourceLimitError,
    RigError,
    SourceError,
)
from bodypad.hookspecs import hookimpl
from bodypad.models import (
    BOW,
    JOINT_NAMES,
    POSE_KEYS,
    Y_POSE,
    PadConfig,
    Pose,
    Rig,
    SkeletonFrame,
)
from bodypad.models.events import (
    CommandEvent,
    EventsOverflowEvent,
    FramesDroppedEvent,
    PluginDisabledEvent,
    PoseChangedEvent,
)
from bodypad.models.grammar import GrammarSpec
from bodypad.pad import Pad, PadState, open
from bodypad.pipeline.grammars import CallbackGrammar, Grammar, History, Observation, PatternGrammar, load_grammar
from bodypad.pipeline.interpret import PoseClassifier, classify_pose
from bodypad.plugins import make_plugin_manager

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "open",
    "Pad",
    "PadState",
    "load_grammar",
    "GrammarSpec",
    "Grammar",
    "PatternGrammar",
    "CallbackGrammar",
    "Observation",
    "History",
    "classify_pose",
    "PoseClassifier",
    "CommandEvent",
    "PoseChangedEvent",
    "FramesDroppedEvent",
    "EventsOverflowEvent",
    "PluginDisabledEvent",
    "hookimpl",
    "make_plugin_manager",
    "Camera",
    "CameraGroup",
    "Rig",
    "PadConfig",
    "Pose",
    "SkeletonFrame",
    "JOINT_NAMES",
    "POSE_KEYS",
    "Y_POSE",
    "BOW",
    "BodypadError",
    "BodypadInputError",
    "RigError",
    "ConfigError",
    "GrammarError",
    "MotionError",
    "SourceError",
    "ResourceLimitError",
    "PluginError",
    "DeviceClosedError",
]
