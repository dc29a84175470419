"""Bundled plugin: network cameras (MJPEG over HTTP, RTSP) through OpenCV/FFmpeg."""
