"""Tessera from Python: run scenes in-process and read what runs write.

>>> import tessera
>>> run = tessera.run("examples/round_cell.json", "runs/round_py")   # doctest: +SKIP
>>> run.summary["status"]                                              # doctest: +SKIP
'done'
>>> run.metrics[["time_s", "seepage"]].tail(1)                        # doctest: +SKIP

``run`` does what ``tessera run`` does, in this process: the same run
directory, bit for bit, for the same scene and seed. Ctrl-C (or a
KeyboardInterrupt from a notebook's stop button) ends the run cleanly at
the end of its step with a checkpoint and ``status: interrupted``, then
raises; ``tessera.run(None, out, resume=out)`` continues it.

Everything is SI: metres, seconds, newtons. The guide is ``docs/python.md``.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping, Sequence, Union

from . import _tessera
from ._run import Frame, Frames, Run, Wall, open_run
from ._sweep import Sweep, open_sweep
from ._tables import read_table

SceneError = _tessera.SceneError
UnstableError = _tessera.UnstableError
__version__: str = _tessera.__version__

__all__ = [
    "Frame",
    "Frames",
    "Run",
    "SceneError",
    "Sweep",
    "UnstableError",
    "Wall",
    "check",
    "open_run",
    "open_sweep",
    "read_table",
    "run",
    "schema",
    "sweep",
]

#: A scene: a path to its JSON file, or the scene itself as a dict.
SceneLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
#: Overrides: ``{"walls[1].velocity": [0, -0.25]}`` or ``["walls[1].velocity=[0,-0.25]"]``.
Sets = Union[Mapping[str, Any], Sequence[str], None]


def _sets(sets: Sets) -> list[str]:
    if sets is None:
        return []
    if isinstance(sets, Mapping):
        return [f"{path}={json.dumps(value)}" for path, value in sets.items()]
    return [str(s) for s in sets]


class _SceneFile:
    """A scene as a file: the path given, or a dict written to a temporary file."""

    def __init__(self, scene: SceneLike) -> None:
        self._temporary: str | None = None
        if isinstance(scene, Mapping):
            fd, self._temporary = tempfile.mkstemp(prefix="tessera-scene-", suffix=".json")
            with os.fdopen(fd, "w") as f:
                json.dump(scene, f)
            self.path = Path(self._temporary)
        else:
            self.path = Path(scene)

    def __enter__(self) -> Path:
        return self.path

    def __exit__(self, *_: object) -> None:
        if self._temporary is not None:
            os.unlink(self._temporary)


def run(
    scene: SceneLike | None,
    out: str | os.PathLike[str],
    threads: int = 1,
    set: Sets = None,  # noqa: A002 - the name of `tessera run --set`
    seed: int | None = None,
    resume: str | os.PathLike[str] | None = None,
    progress_every: float | None = 30.0,
) -> Run:
    """Runs a scene into the run directory ``out`` (new or empty), as
    ``tessera run SCENE --out OUT`` does, and returns the :class:`Run`.

    :param scene: the scene file, or the scene as a dict (a micrometre scene
        says ``"length_unit": "um"``, as a file does); ``None`` with
        ``resume`` continues the run directory's own scene.
    :param threads: worker threads (0: one per core); results do not depend on it.
    :param set: overrides of scene fields, as ``--set`` gives them.
    :param seed: replaces the scene's seed.
    :param resume: a run directory to continue from its checkpoint.
    :param progress_every: seconds between two progress lines on
        ``sys.stderr`` (``None``: none).
    :raises SceneError: bad input, with the field and value named.
    :raises UnstableError: the simulation went unstable (the run directory
        holds the last good state and ``status: unstable``).
    :raises KeyboardInterrupt: after a clean stop on Ctrl-C.
    """
    if scene is None:
        if resume is None:
            raise SceneError("scene: a scene is needed (or resume=DIR)")
        _tessera.run(None, Path(out), threads, _sets(set), seed, Path(resume), progress_every)
        return Run(out)
    with _SceneFile(scene) as path:
        resumed = None if resume is None else Path(resume)
        _tessera.run(path, Path(out), threads, _sets(set), seed, resumed, progress_every)
    return Run(out)


def sweep(
    sweep: str | os.PathLike[str],
    out: str | os.PathLike[str],
    jobs: int = 0,
    threads: int = 1,
    progress_every: float | None = 30.0,
) -> Sweep:
    """Runs the parameter grid of the sweep file ``sweep`` into the new
    directory ``out``, ``jobs`` runs at a time (0: one per core), as
    ``tessera sweep SWEEP --out OUT`` does, and returns the :class:`Sweep`.

    :raises RuntimeError: when some run did not finish (``UnstableError``
        when each of those went unstable); the sweep's table still holds
        every run, with its status.
    """
    _tessera.sweep(Path(sweep), Path(out), jobs, threads, progress_every)
    return Sweep(out)


def check(scene: SceneLike, set: Sets = None, seed: int | None = None) -> str:  # noqa: A002
    """Validates a scene and returns the report ``tessera check`` prints:
    kinds, counts, the time step and what sets it, estimates and warnings."""
    with _SceneFile(scene) as path:
        return _tessera.check(path, _sets(set), seed)


def schema() -> dict[str, Any]:
    """The JSON Schema of scene files."""
    return json.loads(_tessera.schema())
