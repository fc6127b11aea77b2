"""UFF dataset 58 write -> read round trip (exact) and typed errors for other files."""

from __future__ import annotations

import numpy as np
import pytest

from comparisons.testlab import UffError, read_uff58, write_uff58


def _records():
    f = np.arange(0.0, 256.0, 0.125)
    h = 1e-3 / (1 - (f / 19.75) ** 2 + 0.04j * f / 19.75)
    t = np.arange(4096) / 2048.0  # 1/2048 s has 8 significant digits: an ASCII header would round it
    x = 1e-5 * np.sin(2 * np.pi * 19.75 * t) * np.exp(-t)
    return [
        {"kind": "frf", "name": "rotor_end/horizontal / tip/horizontal", "response_node": 1, "response_dir": 2,
         "reference_node": 1, "reference_dir": 2, "x": f, "data": h},
        {"kind": "time", "name": "overhang/vertical", "response_node": 2, "response_dir": 3,
         "reference_node": 0, "reference_dir": 0, "x": t, "data": x},
    ]


def test_round_trip_is_exact(tmp_path):
    recs = _records()
    back = read_uff58(write_uff58(tmp_path / "frf.uff", recs))
    assert len(back) == len(recs)
    for a, b in zip(recs, back):
        for key in ("kind", "name", "response_node", "response_dir", "reference_node", "reference_dir"):
            assert a[key] == b[key], key
        assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["data"], b["data"]), a["name"]
        assert b["data"].dtype == (np.complex128 if a["kind"] == "frf" else np.float64)


def test_other_dataset_or_missing_file_is_a_typed_error_naming_the_file(tmp_path):
    import pyuff

    p = tmp_path / "geometry.uff"
    pyuff.UFF(str(p)).write_sets(pyuff.prepare_15(node_nums=[1, 2], def_cs=[0, 0], disp_cs=[0, 0], color=[1, 1],
                                                  x=[0.0, 1.0], y=[0.0, 0.0], z=[0.0, 0.0]), mode="add")
    with pytest.raises(UffError, match="geometry.uff.*dataset 58.*15"):
        read_uff58(p)
    text = tmp_path / "notes.uff"
    text.write_text("not a universal file\n")
    with pytest.raises(UffError, match="notes.uff"):
        read_uff58(text)
    with pytest.raises(UffError, match="missing.uff.*not found"):
        read_uff58(tmp_path / "missing.uff")


def test_bad_record_is_rejected(tmp_path):
    r = _records()[0] | {"kind": "psd"}
    with pytest.raises(UffError, match="records\\[0\\].kind"):
        write_uff58(tmp_path / "x.uff", [r])
    r = _records()[1] | {"x": _records()[1]["x"][::-1]}
    with pytest.raises(UffError, match="records\\[0\\].x"):
        write_uff58(tmp_path / "x.uff", [r])


def test_frf_records_group_back_by_reference(tmp_path):
    f = np.arange(0.0, 64.0, 0.25)
    h = np.array([1.0 / (1 - (f / 19.0) ** 2 + 0.04j), 0.5 / (1 - (f / 21.0) ** 2 + 0.03j)])
    from comparisons.testlab.uff import frf_to_records, records_to_frf

    recs = frf_to_records(f, h, outputs=[(1, "horizontal"), (2, "horizontal")], reference=(1, "horizontal"))
    recs += frf_to_records(f, h[::-1], outputs=[(1, "vertical"), (2, "vertical")], reference=(1, "vertical"))
    groups = records_to_frf(read_uff58(write_uff58(tmp_path / "frf.uff", recs)), "frf.uff")
    assert sorted(groups) == [(1, 2), (1, 3)]
    assert np.array_equal(groups[(1, 2)]["frf"], h) and np.array_equal(groups[(1, 3)]["frf"], h[::-1])
    assert groups[(1, 3)]["responses"] == [(1, 3), (2, 3)]
    with pytest.raises(UffError, match="t.uff: no FRF records"):
        records_to_frf([{"kind": "time"}], "t.uff")


@pytest.mark.parametrize("unit, spec_type", [("m", 8), ("m/s^2", 12), ("N", 13)])
def test_ordinate_data_type_follows_the_unit(tmp_path, unit, spec_type):
    """UFF specific data type of the ordinate (the UFF 58 spec: 8 displacement, 12 acceleration,
    13 excitation force), read back with pyuff itself."""
    import pyuff

    rec = _records()[1] | {"unit": unit}
    p = write_uff58(tmp_path / "t.uff", [rec])
    s = pyuff.UFF(str(p)).read_sets(0)
    assert int(s["ordinate_spec_data_type"]) == spec_type and s["ordinate_axis_units_lab"].strip() == unit
    with pytest.raises(UffError, match=r"records\[0\]\.unit = 'g'"):
        write_uff58(tmp_path / "t.uff", [rec | {"unit": "g"}])


def test_a_directory_is_not_reported_as_missing(tmp_path):
    with pytest.raises(UffError, match="is a directory"):
        read_uff58(tmp_path)


def test_written_file_is_complete_on_return_and_leaks_no_handle(tmp_path):
    """pyuff's binary writer leaves a handle holding the record's closing lines; write_uff58 must
    leave no open handle of its file behind (checked as the process's open files)."""
    import os

    p = write_uff58(tmp_path / "c.uff", _records())
    fd_dir = f"/proc/{os.getpid()}/fd"
    if not os.path.isdir(fd_dir):
        pytest.skip("no /proc: cannot list open files")
    open_paths = {os.path.realpath(os.path.join(fd_dir, f)) for f in os.listdir(fd_dir)
                  if os.path.exists(os.path.join(fd_dir, f))}
    assert str(p.resolve()) not in open_paths
    assert p.read_bytes().rstrip().endswith(b"-1")
