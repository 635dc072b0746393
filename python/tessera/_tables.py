"""The run directory's CSV tables as pandas DataFrames with typed columns.

Every table is SI, with the unit in the column's name (``time_s``,
``force_N``); an empty field (a value that does not apply, such as the
strain of a wall without a compression stop) reads as NaN.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

#: Columns of text: phases, walls, run ids, statuses and messages.
TEXT_COLUMNS = frozenset({"phase", "wall", "run", "status", "message"})
#: Columns of whole numbers (counts and ids), besides those named ``n_<kind>``.
INTEGER_COLUMNS = frozenset({"step", "cell", "seed", "steps"})


def read_table(path: Path) -> pd.DataFrame:
    """Reads one of a run's tables (``metrics.csv``, ``walls.csv``,
    ``cells.csv``, ``force_displacement.csv``) or a sweep's ``sweep.csv``.

    Text columns are pandas strings, counts are nullable integers
    (``Int64``, so that a missing value stays missing), and every other
    column is a float. A sweep's axis columns keep their values as numbers
    where they all are, and as text otherwise.

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "metrics.csv"
    >>> _ = p.write_text("time_s,step,phase,seepage\\n0,0,relax,\\n0.1,10,relax,2\\n")
    >>> t = read_table(p)
    >>> t.dtypes.astype(str).to_dict()
    {'time_s': 'float64', 'step': 'Int64', 'phase': 'string', 'seepage': 'float64'}
    """
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    for column in table.columns:
        values = table[column].replace("", pd.NA)
        if column in TEXT_COLUMNS:
            table[column] = values.astype("string")
            continue
        numbers = pd.to_numeric(values, errors="coerce")
        if numbers.isna().sum() > values.isna().sum():
            # some value is not a number: an axis of names, kept as text
            table[column] = values.astype("string")
        elif column in INTEGER_COLUMNS or column.startswith("n_"):
            table[column] = numbers.round().astype("Int64")
        else:
            table[column] = numbers.astype("float64")
    return table
