"""Bundled plugin: the synthetic world as a camera backend (``synthetic://``)."""
