"""Universal file format dataset 58 (function at nodal DOF) via pyuff: FRFs and time series.

A record is a plain dict (the JSON-able form used by the experiments)::

    {"kind": "frf" | "time", "name": str, "response_node": int, "response_dir": int,
     "reference_node": int, "reference_dir": int, "x": (m,) abscissa (Hz or s, increasing),
     "data": (m,) complex (frf) or real (time) ordinate,
     "load_case_id": int (optional on write, default 0), "unit": str (write only)}

:func:`read_uff58` adds ``"ordinate_type"``, the UFF specific data type of the ordinate
(8 displacement, 11 velocity, 12 acceleration, 13 force, 0 unknown), and ``"load_case_id"``
(the spin test groups the records of one hit by it: ``docs/spintest.md``).

Direction codes follow UFF: 1..3 = +X, +Y, +Z (here 2 = horizontal y, 3 = vertical z).
UFF function types: 1 = time response, 4 = frequency response function. Records are written
as binary dataset 58 (58b) in double precision with the abscissa stored value by value
("uneven" spacing): the ASCII header holds the increment with 6 digits only (1/2048 s would
come back 2.5e-7 s off after 1000 samples), so this is what makes a write/read round trip
bit-exact. Readers of measured files get both forms (even and uneven, ASCII and binary).
"""

from __future__ import annotations

import gc
import re
import warnings
from pathlib import Path
from typing import Iterable

import numpy as np

__all__ = ["UffError", "write_uff58", "read_uff58", "DIRECTION_CODES", "frf_to_records", "records_to_frf"]

#: UFF direction code of each of our directions.
DIRECTION_CODES = {"horizontal": 2, "vertical": 3}
_FUNC = {"time": 1, "frf": 4}
_KIND = {v: k for k, v in _FUNC.items()}


class UffError(ValueError):
    """A UFF file cannot be written or read as dataset 58 records; the message names the file."""


#: UFF "specific data type" and (length, force) unit exponents of each ordinate unit we write:
#: 8 displacement, 11 velocity, 12 acceleration, 13 excitation force, 0 unknown (an angle).
_ORDINATE_TYPES = {"m": (8, 1, 0), "m/s": (11, 1, 0), "m/s^2": (12, 1, 0), "N": (13, 0, 1), "rad": (0, 0, 0)}


def _load_case(rec: dict, i: int) -> int:
    v = rec.get("load_case_id", 0)
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= int(v) < 10**9:
        raise UffError(f"records[{i}].load_case_id = {v!r}: expected a whole number in [0, 1e9)")
    return int(v)


def _prepare(rec: dict, i: int):
    import pyuff

    kind = rec.get("kind")
    if kind not in _FUNC:
        raise UffError(f"records[{i}].kind = {kind!r}: expected 'frf' or 'time'")
    x = np.asarray(rec["x"], dtype=float)
    dx = np.diff(x)
    if x.ndim != 1 or x.size < 2 or np.any(dx <= 0):
        raise UffError(f"records[{i}].x: must be a strictly increasing 1-d abscissa (Hz or s)")
    data = np.asarray(rec["data"], dtype=complex if kind == "frf" else float)
    if data.shape != x.shape:
        raise UffError(f"records[{i}].data: shape {data.shape} does not match x {x.shape}")
    unit = str(rec.get("unit", "m"))
    if unit not in _ORDINATE_TYPES:
        raise UffError(f"records[{i}].unit = {unit!r}: expected one of {', '.join(_ORDINATE_TYPES)}")
    spec, len_exp, force_exp = _ORDINATE_TYPES[unit]
    return pyuff.prepare_58(
        func_type=_FUNC[kind], id1=str(rec.get("name", f"record {i}"))[:80],
        rsp_node=int(rec.get("response_node", 1)), rsp_dir=int(rec.get("response_dir", 2)),
        ref_node=int(rec.get("reference_node", 0)), ref_dir=int(rec.get("reference_dir", 0)),
        binary=1, data=data, x=x, abscissa_spacing=0, abscissa_min=float(x[0]), abscissa_inc=float(dx[0]),
        ord_data_type=6 if kind == "frf" else 4, num_pts=int(x.size), load_case_id=_load_case(rec, i), ver_num=0,
        # UFF specific data types: 17 time, 18 frequency; the ordinate's follows its unit
        abscissa_spec_data_type=17 if kind == "time" else 18, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
        abscissa_temp_unit_exp=0, abscissa_axis_units_lab="s" if kind == "time" else "Hz",
        ordinate_spec_data_type=spec, ordinate_len_unit_exp=len_exp, ordinate_force_unit_exp=force_exp,
        ordinate_temp_unit_exp=0, ordinate_axis_units_lab=unit,
        orddenom_spec_data_type=13 if kind == "frf" else 0, orddenom_len_unit_exp=0,
        orddenom_force_unit_exp=1 if kind == "frf" else 0, orddenom_temp_unit_exp=0,
        orddenom_axis_units_lab="N" if kind == "frf" else "",
        z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0,
        z_axis_axis_units_lab="", z_axis_value=0.0,
    )


def write_uff58(path: str | Path, records: Iterable[dict]) -> Path:
    """Write records as dataset 58 (overwrites ``path``); returns the path."""
    import pyuff

    p = Path(path)
    sets = [_prepare(r, i) for i, r in enumerate(records)]
    if not sets:
        raise UffError(f"{p}: no records to write")
    if p.exists():
        p.unlink()
    # pyuff 2.5's binary dataset 58 writer reopens the file for each record's closing lines and
    # leaves that handle to the garbage collector (a ResourceWarning per record, and the lines
    # reach the disk only when it is collected). Collect it here, before returning, so the file
    # is complete; only the warnings about this file's handles are silenced.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=ResourceWarning,
                                message=rf"unclosed file <_io\.TextIOWrapper name={re.escape(repr(str(p)))}")
        pyuff.UFF(str(p)).write_sets(sets, mode="add", force_double=True)
        gc.collect()
    return p


def read_uff58(path: str | Path) -> list[dict]:
    """Read every dataset 58 record of ``path``.

    Even and uneven abscissae, ASCII and binary (58b) sets are read alike (``x`` is always
    the abscissa value by value).

    Raises
    ------
    UffError
        If the file is missing, unreadable, or holds no dataset 58 (or other datasets).
    """
    import pyuff

    p = Path(path)
    if not p.exists():
        raise UffError(f"UFF file {str(p)!r}: not found")
    if not p.is_file():
        raise UffError(f"UFF file {str(p)!r}: is a directory or not a regular file; give the .uff file itself")
    try:
        uff = pyuff.UFF(str(p))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exception / parse errors on malformed files
        raise UffError(f"UFF file {str(p)!r}: cannot be parsed as universal file ({exc})") from exc
    if not types or any(t != 58 for t in types):
        raise UffError(f"UFF file {str(p)!r}: expected dataset 58 only, found datasets {sorted(set(types)) or 'none'}")
    sets = uff.read_sets()
    sets = [sets] if isinstance(sets, dict) else sets
    out = []
    for s in sets:
        ft = int(s["func_type"])
        if ft not in _KIND:
            raise UffError(f"UFF file {str(p)!r}: dataset 58 function type {ft} (only 1 time, 4 FRF supported)")
        kind = _KIND[ft]
        data = np.asarray(s["data"])
        out.append({
            "kind": kind, "name": str(s.get("id1", "")).strip(),
            "response_node": int(s["rsp_node"]), "response_dir": int(s["rsp_dir"]),
            "reference_node": int(s["ref_node"]), "reference_dir": int(s["ref_dir"]),
            "x": np.asarray(s["x"], dtype=float),
            "data": data.astype(complex) if kind == "frf" else data.real.astype(float),
            "load_case_id": int(s.get("load_case_id", 0)),
            "ordinate_type": int(s.get("ordinate_spec_data_type", 0)),
        })
    return out


def frf_to_records(freq_hz, h1, *, outputs: Iterable[tuple[int, str]], reference: tuple[int, str],
                   names: Iterable[str] | None = None, unit: str = "m/s^2") -> list[dict]:
    """FRF records (one per output) for :func:`write_uff58`.

    Parameters
    ----------
    freq_hz : (m,) frequencies, Hz.
    h1 : (n_out, m) complex FRFs.
    outputs : ``(node, direction)`` per output, direction ``"horizontal"`` / ``"vertical"``
        (node numbers: 1-based sensor index, the hammer point its own number).
    reference : ``(node, direction)`` of the input.
    names : optional record names (default ``"node:dir/ref_node:ref_dir"``).
    unit : the response's unit, the FRF's numerator (default ``"m/s^2"``: accelerance per N).
    """
    outs = list(outputs)
    h = np.atleast_2d(np.asarray(h1))
    if h.shape[0] != len(outs):
        raise UffError(f"outputs: {len(outs)} entries for {h.shape[0]} FRFs")
    labels = list(names) if names is not None else [f"{n}:{d}/{reference[0]}:{reference[1]}" for n, d in outs]
    return [{"kind": "frf", "name": labels[i], "response_node": int(n), "response_dir": DIRECTION_CODES[d],
             "reference_node": int(reference[0]), "reference_dir": DIRECTION_CODES[reference[1]],
             "x": np.asarray(freq_hz, dtype=float), "data": h[i], "unit": unit} for i, (n, d) in enumerate(outs)]


def records_to_frf(records: Iterable[dict], source: str = "<records>") -> dict[tuple[int, int], dict]:
    """Group FRF records by reference (node, direction code) into arrays for identification.

    Returns ``{(ref_node, ref_dir): {"freq_hz": (m,), "frf": (n_out, m), "names": [...],
    "responses": [(node, dir), ...]}}``; time records are skipped. Records of one reference
    must share the frequency axis (else :class:`UffError` naming ``source``).
    """
    groups: dict[tuple[int, int], dict] = {}
    for r in records:
        if r["kind"] != "frf":
            continue
        key = (int(r["reference_node"]), int(r["reference_dir"]))
        g = groups.setdefault(key, {"freq_hz": np.asarray(r["x"], dtype=float), "frf": [], "names": [],
                                    "responses": []})
        if g["freq_hz"].shape != np.shape(r["x"]) or not np.allclose(g["freq_hz"], r["x"], rtol=1e-9, atol=0):
            raise UffError(f"{source}: FRFs of reference {key} have different frequency axes ({r['name']!r})")
        g["frf"].append(np.asarray(r["data"], dtype=complex))
        g["names"].append(r["name"])
        g["responses"].append((int(r["response_node"]), int(r["response_dir"])))
    if not groups:
        raise UffError(f"{source}: no FRF records (dataset 58 function type 4)")
    for g in groups.values():
        g["frf"] = np.array(g["frf"])
    return groups
