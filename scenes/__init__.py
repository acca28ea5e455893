"""Shipped scenes (``detec_mwir.xml``, ``detec_lwir.xml``) and their data (``data/``).

Ships inside the wheel as ``mitsuba_ir.scenes``; :func:`path` gives a file's location."""
from pathlib import Path

HERE = Path(__file__).resolve().parent


def path(name: str) -> Path:
    """Absolute path of a shipped scene file, e.g. ``path("detec_mwir.xml")``."""
    return HERE / name
