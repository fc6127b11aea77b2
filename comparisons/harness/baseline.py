"""Regression baselines: key numbers of a model, stored as JSON, compared with tolerances.

Regenerate the shipped glider baseline with::

    rotorstab regress --update

(it prints what changed). Each quantity has its own absolute tolerance, chosen from the
accuracy of the method that produces it, so that a real change of the model or of the
code is flagged while round-off is not.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from physical_description import Description

from comparisons.results import defaults
from comparisons.results.schema import SCHEMA, stamp

__all__ = ["TOLERANCES", "compute_baseline", "compare_baseline", "load_baseline", "write_baseline",
           "default_baseline_path", "BaselineDiff", "BaselineError"]

#: Speeds whose exponents are pinned (rpm): below, near and in the band, and the top speed.
LINEAR_SPEEDS_RPM = (600.0, 1125.0, 1300.0, 2500.0)
#: Multibody speeds (each costs a few seconds): stable point of the paper and the band centre.
MBS_SPEEDS_RPM = (1125.0, 1300.0)

#: Absolute tolerance per quantity and why.
TOLERANCES: dict[str, tuple[float, str]] = {
    "natural_frequencies_hz": (1e-7, "FE eigenvalues: round-off only (~1e-12 relative)"),
    "unstable_bands_rpm": (0.1, "edges refined by Brent to 0.05 rpm"),
    "floquet_max_real_exponent_1_s": (1e-7, "Floquet multipliers accurate to ~1e-10, exponent error < 1e-8 1/s"),
    "hill_max_real_exponent_1_s": (1e-6, "Hill L=2 vs Floquet differ by < 1e-6 1/s on the glider"),
    "critical_speeds_1x_rpm": (0.05, "crossings refined by Brent to < 0.01 rpm"),
    "mbs_max_real_exponent_1_s": (5e-5, "deterministic seeds and step sizes; Newton tolerance 1e-10 keeps the "
                                        "identified value reproducible far below the 1e-3 acceptance"),
}


class BaselineError(ValueError):
    """A baseline file is missing, unreadable or of another schema."""


def default_baseline_path() -> Path:
    return Path(str(resources.files("comparisons.harness").joinpath("baselines", "glider.json")))


def compute_baseline(desc: Description, *, include_mbs: bool = True, progress=None) -> dict:
    """Recompute the key numbers of ``desc``; ``progress(done, total)`` after each multibody speed."""
    from linear_models.campbell import campbell
    from linear_models.fem import modes_at_rest
    from linear_models.stability_map import stability_map

    from comparisons.harness.validation import identify_mbs, predict

    q: dict[str, Any] = {}
    q["natural_frequencies_hz"] = modes_at_rest(desc).natural_frequencies_hz.tolist()
    m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], defaults.map_speeds_rpm())
    q["unstable_bands_rpm"] = [list(b) for b in m.unstable_bands_rpm[0][0]]
    fl, hi = {}, {}
    for s in LINEAR_SPEEDS_RPM:
        p = predict(desc, s)
        fl[f"{s:g}"] = p.floquet_max_real_exponent
        hi[f"{s:g}"] = p.hill_max_real_exponent
    q["floquet_max_real_exponent_1_s"] = fl
    q["hill_max_real_exponent_1_s"] = hi
    c = campbell(desc, np.linspace(0.0, defaults.OPERATING_RANGE_RPM[1], 126), n_modes=1).to_dict()
    q["critical_speeds_1x_rpm"] = {f"mode{i + 1}_{k}": v for i, cs in enumerate(c["critical_speeds_rpm"])
                                   for k, v in cs.items() if k.endswith("1x")}
    if include_mbs:  # the multibody runs are what takes long (the linear part is ~1 s)
        mbs = {}
        for s in MBS_SPEEDS_RPM:
            mbs[f"{s:g}"] = identify_mbs(desc, s).max_real_exponent
            if progress is not None:
                progress(len(mbs), len(MBS_SPEEDS_RPM))
        q["mbs_max_real_exponent_1_s"] = mbs
    return stamp({"regenerate": "rotorstab regress --update", "config": desc.to_dict(), "quantities": q}, "baseline")


def load_baseline(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise BaselineError(f"baseline {str(path)!r}: cannot read ({exc.strerror})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise BaselineError(f"baseline {str(path)!r}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict) or data.get("schema") != SCHEMA or data.get("kind") != "baseline":
        data = data if isinstance(data, dict) else {}
        raise BaselineError(f"baseline {str(path)!r}: schema = {data.get('schema')!r}, kind = {data.get('kind')!r}, "
                            f"expected {SCHEMA!r}, 'baseline'")
    return data


def write_baseline(path: Path, data: dict) -> None:
    """Write a baseline atomically (see :func:`comparisons.results.jsonio.write_json`)."""
    from comparisons.results.jsonio import write_json

    write_json(path, data)


def _flat(prefix: str, v: Any) -> list[tuple[str, Any]]:
    if isinstance(v, dict):
        return [r for k, x in v.items() for r in _flat(f"{prefix}[{k}]", x)]
    if isinstance(v, list):
        return [r for i, x in enumerate(v) for r in _flat(f"{prefix}[{i}]", x)] or [(prefix, [])]
    return [(prefix, v)]


@dataclass(frozen=True)
class DiffRow:
    quantity: str
    baseline: Any
    current: Any
    delta: float | None
    tolerance: float
    status: str  # "ok", "changed", "missing", "new"

    def to_dict(self) -> dict:
        return {"quantity": self.quantity, "baseline": self.baseline, "current": self.current,
                "delta": self.delta, "tolerance": self.tolerance, "status": self.status}


@dataclass(frozen=True)
class BaselineDiff:
    rows: tuple[DiffRow, ...]

    @property
    def ok(self) -> bool:
        return all(r.status == "ok" for r in self.rows)

    def to_dict(self) -> dict:
        return {"ok": self.ok, "n_changed": sum(r.status != "ok" for r in self.rows),
                "rows": [r.to_dict() for r in self.rows]}

    def to_text(self, changed_only: bool = False) -> str:
        rows = [r for r in self.rows if not changed_only or r.status != "ok"]
        head = f"{'quantity':58s} {'baseline':>16s} {'current':>16s} {'|delta|':>10s} {'tol':>8s}  status"
        lines = [head, "-" * len(head)]
        for r in rows:
            def f(x):
                if isinstance(x, float):
                    return f"{x:16.9g}"
                return f"{str(x):>16s}"
            d = f"{r.delta:10.2e}" if r.delta is not None else f"{'-':>10s}"
            lines.append(f"{r.quantity:58s} {f(r.baseline)} {f(r.current)} {d} {r.tolerance:8.0e}  {r.status}")
        n = sum(r.status != "ok" for r in self.rows)
        lines.append(f"{'REGRESSION' if n else 'OK'}: {n} of {len(self.rows)} quantities outside tolerance")
        return "\n".join(lines)


def compare_baseline(base: dict, current: dict) -> BaselineDiff:
    """Compare quantity by quantity; quantities present on one side only are reported."""
    rows = []
    bq, cq = base.get("quantities", {}), current.get("quantities", {})
    for key in sorted(set(bq) | set(cq)):
        tol = TOLERANCES.get(key, (0.0, ""))[0]
        if key not in cq:
            # a baseline quantity not recomputed (e.g. --linear-only) is not a regression
            continue
        bf = dict(_flat(key, bq[key])) if key in bq else {}
        cf = dict(_flat(key, cq[key]))
        for q in sorted(set(bf) | set(cf)):
            b, c = bf.get(q), cf.get(q)
            if b is None or c is None:
                rows.append(DiffRow(q, b, c, None, tol, "missing" if c is None else "new"))
                continue
            if isinstance(b, list) or isinstance(c, list):
                b_arr, c_arr = np.atleast_1d(np.asarray(b, float)), np.atleast_1d(np.asarray(c, float))
                if b_arr.shape != c_arr.shape:
                    rows.append(DiffRow(q, b, c, None, tol, "changed"))
                    continue
                d = float(np.max(np.abs(b_arr - c_arr))) if b_arr.size else 0.0
            else:
                d = abs(float(b) - float(c))
            rows.append(DiffRow(q, b, c, d, tol, "ok" if d <= tol else "changed"))
    return BaselineDiff(tuple(rows))
