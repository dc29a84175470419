"""Typed models for every file and message bodypad reads or writes."""

from bodypad.models.body import BodyDimensions
from bodypad.models.camera import CameraSpec, Rig
from bodypad.models.config import PadConfig
from bodypad.models.events import Event, EventAdapter
from bodypad.models.grid import VoxelGridSpec
from bodypad.models.pose import BOW, POSE_KEYS, Y_POSE, Pose
from bodypad.models.skeleton import BONE_GROUPS, BONES, JOINT_INDEX, JOINT_NAMES, SkeletonFrame

__all__ = [
    "BodyDimensions", "CameraSpec", "Rig", "PadConfig", "Event", "EventAdapter", "VoxelGridSpec",
    "Pose", "POSE_KEYS", "Y_POSE", "BOW", "JOINT_NAMES", "JOINT_INDEX", "BONES", "BONE_GROUPS",
    "SkeletonFrame",
]
