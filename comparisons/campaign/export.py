"""Flatten the results database into one table for users' own analysis (CSV, or Parquet)."""

from __future__ import annotations

import csv
from pathlib import Path

from comparisons.campaign.summary import export_rows
from comparisons.campaign.store import CampaignStore

__all__ = ["ExportError", "export_table"]


class ExportError(ValueError):
    """The export target cannot be written (names the option and the value)."""


def export_table(store: CampaignStore, path: str | Path, *, fmt: str = "csv") -> int:
    """Write one row per task of the newest plan to ``path``; returns the number of rows.

    ``fmt`` is ``"csv"`` (stdlib) or ``"parquet"`` (needs pyarrow).
    """
    rows = export_rows(store)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    p = Path(path)
    if fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as exc:
            raise ExportError(f"--parquet = {str(p)!r}: needs pyarrow (pip install pyarrow); use --csv") from exc
        pq.write_table(pa.Table.from_pylist(rows), p)
        return len(rows)
    if fmt != "csv":
        raise ExportError(f"format = {fmt!r}: expected 'csv' or 'parquet'")
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    return len(rows)
