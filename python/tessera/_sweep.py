"""A sweep directory read back: its table (``sweep.csv``) and its runs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from ._run import Run
from ._tables import read_table


class Sweep:
    """A sweep directory (``tessera sweep``'s ``--out`` or ``--plan``)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not (self.path / "plan.json").is_file():
            raise FileNotFoundError(f"{self.path}: not a sweep directory (no plan.json)")

    def __repr__(self) -> str:
        return f"Sweep({str(self.path)!r}, runs={len(self.plan['runs'])})"

    @property
    def plan(self) -> dict[str, Any]:
        """``plan.json``: the axes, the seeds and every run with the values it sets."""
        return json.loads((self.path / "plan.json").read_text())

    @property
    def table(self) -> pd.DataFrame:
        """``sweep.csv``: one row per run, with its axis values, status and final metrics
        (``PHASE.metric`` columns at each phase's end)."""
        path = self.path / "sweep.csv"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: missing (collect a planned sweep with `tessera sweep --collect`)")
        return read_table(path)

    @property
    def runs(self) -> dict[str, Run]:
        """The runs written so far, by id (``run_000``, ...)."""
        runs = {}
        for planned in self.plan["runs"]:
            path = self.path / "runs" / planned["id"]
            if path.is_dir():
                runs[planned["id"]] = Run(path)
        return runs


def open_sweep(path: str | Path) -> Sweep:
    """The sweep directory at ``path``."""
    return Sweep(path)
