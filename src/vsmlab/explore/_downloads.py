"""What the explorer's download buttons give: the figure, the numbers and the mechanism file.

Each function returns ``(file name, MIME type, bytes)``; the page hands the bytes to the browser.  The files
are the ones the command line writes: the map's numbers are ``vsmlab map --data`` CSV, the mechanism is a
``vsmlab.io`` TOML file that ``--mechanism`` reads back, the figure is drawn by :mod:`vsmlab.viz`.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import tempfile

from ..io import float_text, mechanism_to_toml, write_map_data
from ..errors import OptionError
from ._state import QUANTITY_TEXT, MapResult, PoseState

__all__ = ["DOWNLOADS", "download", "figure_file", "map_csv_file", "pose_json_file", "pose_csv_file",
           "mechanism_file"]

#: The downloads by key: what the page's menu shows.
DOWNLOADS = {
    "figure-png": "figure (PNG)",
    "figure-svg": "figure (SVG)",
    "map-csv": "map numbers (CSV)",
    "pose-json": "pose numbers (JSON)",
    "pose-csv": "pose numbers (CSV)",
    "mechanism-toml": "mechanism (TOML)",
}


def _stem(pose: PoseState) -> str:
    """A file-name stem from the design and solution: ``4RhRR_1-1-1-1``."""
    name = re.sub(r"[^A-Za-z0-9.+-]+", "_", pose.mechanism.name.replace("^", "h")).strip("_") or "mechanism"
    return f"{name}_{'-'.join(str(s) for s in pose.solution)}"


def figure_file(mp: MapResult, pose: PoseState, fmt: str):
    """The map with the pose and its ellipses beside the mechanism (:func:`vsmlab.viz.pose_figure`)."""
    from ..viz import figure_bytes, pose_figure, map_title
    title = map_title(pose.mechanism, pose.solution, mp.quantity, mp.values, ws=mp.ws)
    title += f"\npose ({pose.x[0]:.4g}, {pose.x[1]:.4g})"
    if any(pose.load):
        title += f", load ({pose.load[0]:g}, {pose.load[1]:g})"
    fig = pose_figure(mp.ws, mp.values, pose.x, {"min": pose.rng.minimum.K[0], "max": pose.rng.maximum.K[0],
                                                   "current": pose.K},
                      label=QUANTITY_TEXT.get(mp.quantity, mp.quantity), title=title)
    mime = {"png": "image/png", "svg": "image/svg+xml"}[fmt]
    return f"{_stem(pose)}.{fmt}", mime, figure_bytes(fig, fmt)


def map_csv_file(mp: MapResult, pose: PoseState):
    """The numbers behind the map, as ``vsmlab map --data F.csv`` writes them."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "map.csv")
        write_map_data(path, mp.ws, mp.values, mp.quantity, mp.rng)
        with open(path, "rb") as fh:
            data = fh.read()
    return f"{_stem(pose)}_{mp.quantity}.csv", "text/csv", data


def pose_json_file(mp: MapResult, pose: PoseState):
    """The pose's numbers (:meth:`PoseState.numbers`) and what the map shows, as JSON."""
    data = pose.numbers()
    data["map"] = {"quantity": mp.quantity, "grid": mp.grid_text, "mean": mp.mean if mp.finite.size else None,
                   "points": mp.ws.n_points, "seconds": mp.seconds}
    return f"{_stem(pose)}_pose.json", "application/json", (json.dumps(data, indent=1, allow_nan=False) + "\n").encode()


def _flat(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _flat(f"{prefix}[{i}]", v, out)
    else:
        out.append((prefix, value))


def pose_csv_file(mp: MapResult, pose: PoseState):
    """The pose's numbers as rows ``name,value`` (floats as the shortest text that reads back exactly)."""
    rows = []
    _flat("", pose.numbers(), rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["name", "value"])
    for k, v in rows:
        w.writerow([k, "" if v is None else float_text(v) if isinstance(v, float) else v])
    return f"{_stem(pose)}_pose.csv", "text/csv", buf.getvalue().encode()


def mechanism_file(mp: MapResult, pose: PoseState):
    """The mechanism as a TOML file (:func:`vsmlab.io.mechanism_to_toml`)."""
    return f"{_stem(pose)}.toml", "application/toml", mechanism_to_toml(pose.mechanism).encode()


def download(kind: str, mp: MapResult, pose: PoseState):
    """``(file name, MIME type, bytes)`` of the download ``kind`` (a key of :data:`DOWNLOADS`).

    Raises
    ------
    OptionError
        For an unknown kind.
    """
    if kind == "figure-png":
        return figure_file(mp, pose, "png")
    if kind == "figure-svg":
        return figure_file(mp, pose, "svg")
    makers = {"map-csv": map_csv_file, "pose-json": pose_json_file, "pose-csv": pose_csv_file,
              "mechanism-toml": mechanism_file}
    if kind not in makers:
        raise OptionError(f"unknown download {kind!r}; allowed: {', '.join(DOWNLOADS)}")
    return makers[kind](mp, pose)
