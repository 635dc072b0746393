"""A run directory read back: its summary, tables, frames and walls.

The files are those of ``docs/run-directory.md``; everything is SI (metres,
seconds, newtons). Frames are read when asked for, one at a time, so that a
run of thousands of frames opens at once.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Iterator, Sequence, overload

import numpy as np
import pandas as pd

from . import _tessera
from ._tables import read_table


@dataclass(frozen=True)
class Wall:
    """One wall at a frame's time."""

    #: The wall's name in the scene.
    name: str
    #: A point of its plane, m (three components, z = 0 in 2D).
    point: np.ndarray
    #: Its unit normal, towards the particles it holds.
    normal: np.ndarray
    #: The force the particles exert on it, N.
    force: np.ndarray
    #: The outline drawn in frames and pictures: two ends (2D) or four corners (3D), m.
    outline: np.ndarray


@dataclass(frozen=True)
class Frame:
    """The particles of one frame, in ascending particle id.

    Vectors have the scene's dimension D as their second axis: ``positions``
    is N x D in metres.
    """

    #: Simulated time, s.
    time: float
    #: Stable particle ids.
    id: np.ndarray
    #: Each particle's kind, by name (``"M"``, ``"C"``, ...).
    kind: np.ndarray
    #: Each particle's cell id, -1 for none.
    cell_id: np.ndarray
    #: Positions, m (N x D).
    positions: np.ndarray
    #: Radii, m.
    radius: np.ndarray
    #: Velocities, m/s (N x D).
    velocity: np.ndarray
    #: Total forces, N (N x D).
    force: np.ndarray
    #: Net contact-force magnitudes, N.
    contact_force: np.ndarray
    #: The walls at this time (empty for a scene without walls).
    walls: list[Wall] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.id)

    def of_kind(self, name: str) -> np.ndarray:
        """A boolean mask of the particles of kind ``name``."""
        return self.kind == name


def _read_frame(path: Path, dimension: int, walls_path: Path | None) -> Frame:
    raw = _tessera.read_frame(path)
    vectors = lambda name: np.frombuffer(raw[name], dtype="<f8").reshape(-1, 3)[:, :dimension].copy()  # noqa: E731
    scalars = lambda name, dtype: np.frombuffer(raw[name], dtype=dtype).copy()  # noqa: E731
    names = np.array(raw["kind_names"] or ["?"], dtype=object)
    kind_index = scalars("kind", "<i8")
    known = (kind_index >= 0) & (kind_index < len(names))
    kind = np.where(known, names[np.clip(kind_index, 0, len(names) - 1)], "?")
    walls = []
    if walls_path is not None and walls_path.is_file():
        walls = [
            Wall(w["name"], np.array(w["point"]), np.array(w["normal"]), np.array(w["force"]), np.array(w["outline"]))
            for w in _tessera.read_walls(walls_path)
        ]
    return Frame(
        time=float(raw["time"]),
        id=scalars("id", "<i8"),
        kind=kind.astype(object),
        cell_id=scalars("cell_id", "<i8"),
        positions=vectors("position"),
        radius=scalars("radius", "<f8"),
        velocity=vectors("velocity"),
        force=vectors("force"),
        contact_force=scalars("contact_force", "<f8"),
        walls=walls,
    )


class Frames(Sequence[Frame]):
    """A run's frames, in time order, read from ``frames.pvd`` and loaded
    when indexed (``run.frames[-1]``); ``times`` gives every frame's time
    without reading one."""

    def __init__(self, run: Run) -> None:
        self._run = run
        self._entries: list[tuple[float, str, str | None]] = []
        pvd = run.path / "frames.pvd"
        if not pvd.is_file():
            return
        walls: dict[float, str] = {}
        particles: list[tuple[float, str]] = []
        for ds in ET.parse(pvd).getroot().iter("DataSet"):
            time, file = float(ds.get("timestep", "0")), ds.get("file", "")
            (walls.__setitem__(time, file) if ds.get("part") == "1" else particles.append((time, file)))
        self._entries = [(t, f, walls.get(t)) for t, f in particles]

    def __len__(self) -> int:
        return len(self._entries)

    @overload
    def __getitem__(self, i: int) -> Frame: ...
    @overload
    def __getitem__(self, i: slice) -> list[Frame]: ...
    def __getitem__(self, i: int | slice) -> Frame | list[Frame]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        _, file, walls = self._entries[i]
        return _read_frame(self._run.path / file, self._run.dimension, walls and self._run.path / walls)

    def __iter__(self) -> Iterator[Frame]:
        return (self[k] for k in range(len(self)))

    @property
    def times(self) -> np.ndarray:
        """Every frame's simulated time, s."""
        return np.array([t for t, _, _ in self._entries])


class Run:
    """A run directory (``tessera run``'s, or one of a sweep's runs).

    >>> run = tessera.open_run("runs/round")        # doctest: +SKIP
    >>> run.summary["status"], len(run.frames)      # doctest: +SKIP
    ('done', 7)
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_dir():
            raise FileNotFoundError(f"{self.path}: not a run directory")

    def __repr__(self) -> str:
        status = self.summary.get("status", "no summary") if (self.path / "summary.json").is_file() else "no summary"
        return f"Run({str(self.path)!r}, status={status!r})"

    def _json(self, name: str) -> dict[str, Any]:
        path = self.path / name
        if not path.is_file():
            raise FileNotFoundError(f"{path}: missing (a run still going, or one that never started)")
        return json.loads(path.read_text())

    def _table(self, name: str) -> pd.DataFrame:
        return read_table(self.path / name)

    @property
    def summary(self) -> dict[str, Any]:
        """``summary.json``: ``status`` (``done``, ``unstable``, ``interrupted``), steps, times, metrics, phases."""
        return self._json("summary.json")

    @property
    def provenance(self) -> dict[str, Any]:
        """``provenance.json``: program, version, seed, command, rules and the simulation's parameters."""
        return self._json("provenance.json")

    @cached_property
    def scene(self) -> dict[str, Any]:
        """The scene as run (``scene.resolved.json``, in SI)."""
        return self._json("scene.resolved.json")

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return int(self.scene.get("dimension", 2))

    @property
    def metrics(self) -> pd.DataFrame:
        """``metrics.csv``: one row per metrics interval (energies, speeds, cells, seepage, buckles, ...)."""
        return self._table("metrics.csv")

    @property
    def walls(self) -> pd.DataFrame:
        """``walls.csv``: one row per metrics interval and wall (travel, point, force)."""
        return self._table("walls.csv")

    @property
    def force(self) -> pd.DataFrame:
        """``force_displacement.csv``: each moving wall's displacement, strain and force (eq 13's in 2D)."""
        return self._table("force_displacement.csv")

    @property
    def cells(self) -> pd.DataFrame:
        """``cells.csv``: one row per frame and cell (counts, centroid, area or volume, shape, seepage)."""
        return self._table("cells.csv")

    @property
    def frames(self) -> Frames:
        """The frames, in time order."""
        return Frames(self)

    def frame(self, i: int) -> Frame:
        """Frame ``i`` (negative from the end: ``run.frame(-1)`` is the last)."""
        return self.frames[i]


def open_run(path: str | Path) -> Run:
    """The run directory at ``path``."""
    return Run(path)
