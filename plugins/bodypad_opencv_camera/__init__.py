"""Bundled plugin: live USB cameras through OpenCV (scheme ``camera``)."""
