"""Which files are videos, by their suffix: what the video source opens and what a file given
alone (``--file hand.mp4``) is taken for, known without importing OpenCV."""

from __future__ import annotations

from pathlib import Path

VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm", ".mpg", ".mpeg")


def is_video(path: str | Path) -> bool:
    """Whether ``path`` names a video file (by its suffix, in any case)."""
    return Path(path).suffix.lower() in VIDEO_SUFFIXES
