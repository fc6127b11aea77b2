"""Property: any valid description, however a script built it, is written and read back exactly.

``dumps_description`` -> a file -> ``load_description`` must give the same description, field
by field and bit for bit, and the constructor must have stored plain Python types (``float``,
``int``, ``str``, tuples of those), whatever the script passed: numpy scalars of any width,
numpy arrays or lists for the sequences. The reference is the value the script passed itself
(converted to a Python float or int by Python), never the code under test.

The generated descriptions are valid by construction (the windows, orderings and inertia
triangle of :mod:`physical_description`), so no example is thrown away; the two
properties with 40 examples each run in ~1 s.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from physical_description import (
    Description,
    TubeSectionSpec,
    description_from_dict,
    dumps_description,
    load_description,
)

#: Examples per property: enough to mix every numpy kind into every field several times,
#: few enough to keep the file near a second.
EXAMPLES = 40

#: How a script may hand over one number: as itself or as a numpy scalar of the field's kind.
FLOAT_KINDS = (float, np.float64, np.float32, np.array)  # np.array(x): a 0-d array
INT_KINDS = (int, np.int64, np.int32, np.array)
#: ... and one sequence: tuple, list or numpy array.
SEQUENCE_KINDS = (tuple, list, np.array)


def _real(lo: float, hi: float):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


def _script_value(draw, value, kinds):
    """(``value`` as a script might pass it, the plain Python value that is: ``.item()`` of numpy)."""
    wrapped = draw(st.sampled_from(kinds))(value)
    return wrapped, (wrapped.item() if isinstance(wrapped, np.ndarray | np.generic) else wrapped)


@st.composite
def descriptions(draw):
    """(sections as a script passes them, the same sections as plain Python values).

    Each number is drawn, wrapped, and its plain value is what the dependent numbers are made
    from (a float32 length rounds; the sleeves and sensors must lie inside the rounded one).
    """
    given_: dict = {"tube": {}, "rotor": {}, "damping": {}, "rig": {}}
    plain: dict = {"tube": {}, "rotor": {}, "damping": {}, "rig": {}}

    def number(sec, key, value, kinds=FLOAT_KINDS):
        given_[sec][key], plain[sec][key] = _script_value(draw, value, kinds)
        return plain[sec][key]

    def sequence(sec, key, values):
        given_[sec][key] = draw(st.sampled_from(SEQUENCE_KINDS))(values)
        plain[sec][key] = list(values)

    length = number("tube", "length_m", draw(_real(0.5, 20.0)))
    fractions = sorted(set(draw(st.lists(_real(0.0, 0.95), min_size=2, max_size=5))))
    sleeves = [f * length for f in fractions]
    # (span ends closer than physical_description.MIN_SPAN_FRACTION of the length are refused)
    if len(sleeves) < 2 or any(b - a < 1e-3 * length for a, b in zip([0.0, *sleeves], sleeves) if b > 0.0):
        sleeves = [0.0, 0.5 * length]
    sequence("tube", "sleeve_positions_m", sleeves)
    outer = number("tube", "outer_diameter_m", draw(_real(1e-3, 0.5)))
    number("tube", "wall_thickness_m", draw(_real(0.01, 0.5)) * 0.5 * outer)
    number("tube", "youngs_modulus_pa", draw(_real(1e8, 1e12)))
    number("tube", "density_kg_m3", draw(_real(100.0, 2e4)))
    number("tube", "added_mass_kg_per_m", draw(_real(0.0, 100.0)))
    number("tube", "elements_per_span", draw(st.integers(1, 200)), INT_KINDS)
    number("tube", "stiffness_factor_z", draw(_real(0.01, 100.0)))
    jm = number("rotor", "mean_tilt_inertia_kg_m2", draw(_real(1e-3, 10.0)))
    dj = number("rotor", "inertia_asymmetry_kg_m2", draw(_real(-0.9, 0.9)) * jm)
    j1, j2 = jm - dj, jm + dj
    # inside the rigid-body triangle |J1 - J2| <= J_e <= J1 + J2, 1 % of its width from its edges
    number("rotor", "polar_inertia_kg_m2", abs(j1 - j2) + draw(_real(0.01, 0.99)) * 2.0 * min(j1, j2))
    number("rotor", "mass_kg", draw(_real(0.0, 100.0)))
    number("damping", "modal_damping_ratio", draw(_real(0.0, 0.99)))
    fs = number("rig", "sample_rate_hz", draw(_real(100.0, 1e5)))
    number("rig", "hammer_pulse_s", min(1.0, 2.0 / fs * draw(_real(1.01, 100.0))))
    number("rig", "unbalance_kg_m", draw(_real(0.0, 1.0)))
    number("rig", "noise_ratio", draw(_real(0.0, 1.0)))
    number("rig", "blade_angle_deg", draw(_real(-360.0, 360.0)))
    if draw(st.booleans()):  # a stepped tube: 1-3 sections, some with their own values
        cuts = sorted(set(draw(st.lists(_real(0.05, 0.95), min_size=0, max_size=2))))
        ends = [c * length for c in cuts if min(abs(c * length - x) for x in sleeves) >= 1e-3 * length]
        ends = [x for i, x in enumerate(ends) if i == 0 or x - ends[i - 1] >= 1e-3 * length] + [length]
        secs = []
        for x_end in ends:
            sec = {"x_end_m": x_end}
            if draw(st.booleans()):  # never thinner than the tube's wall allows
                sec["outer_diameter_m"] = _script_value(draw, outer * draw(_real(1.0, 2.0)), FLOAT_KINDS)[0]
            if draw(st.booleans()):
                sec["youngs_modulus_pa"] = _script_value(draw, draw(_real(1e8, 1e12)), FLOAT_KINDS)[0]
            secs.append(sec)
        given_["tube"]["sections"] = secs
    if draw(st.booleans()):  # the sleeves as [[supports]] of any kind instead
        sups = []
        for x in sleeves:
            kind = draw(st.sampled_from(("pinned", "clamped", "elastic")))
            sup = {"x_m": x, "kind": kind}
            if kind == "elastic":  # a translational spring > 0 keeps every support holding the tube
                sup.update(stiffness_n_m=draw(_real(1.0, 1e12)), rotational_stiffness_n_m_rad=draw(_real(0.0, 1e6)),
                           damping_n_s_m=draw(_real(0.0, 1e3)))
            sups.append(sup)
        given_["supports"] = sups
        del given_["tube"]["sleeve_positions_m"], plain["tube"]["sleeve_positions_m"]
    if draw(st.booleans()):
        number("rotor", "offset_m", draw(_real(0.0, 2.0)))
    if draw(st.booleans()):  # two stations (tip, one on the overhang), or the defaults
        x = sleeves[-1] + draw(_real(0.05, 0.95)) * (length - sleeves[-1])
        given_["rig"]["sensor_names"] = draw(st.sampled_from((list, tuple, np.array)))(["tip", "mid"])
        plain["rig"]["sensor_names"] = ["tip", "mid"]
        sequence("rig", "sensor_positions_m", [length, x])
    return given_, plain


def _assert_plain(d: Description) -> None:
    for section in (d.tube, d.rotor, d.damping, d.rig, *d.tube.sections, *d.supports):
        for f in dataclasses.fields(section):
            v = getattr(section, f.name)
            if f.name == "sections":
                continue  # each section is checked as a spec of its own
            items = v if isinstance(v, tuple) else (v,)
            assert type(v) in (float, int, str, tuple, type(None)), (f.name, type(v))
            # a section's value left to the tube's is None
            allowed = (float, int, str, type(None)) if isinstance(section, TubeSectionSpec) else (float, int, str)
            assert all(type(x) in allowed for x in items), (f.name, [type(x) for x in items])


def _assert_same(got: Description, want: Description) -> None:
    assert repr(got.supports) == repr(want.supports), "supports read back differ"
    for sec in ("tube", "rotor", "damping", "rig"):
        g, w = getattr(got, sec), getattr(want, sec)
        for f in dataclasses.fields(g):
            a, b = getattr(g, f.name), getattr(w, f.name)
            # exact: the same bits (repr of a float is its shortest exact decimal)
            assert repr(a) == repr(b), f"{sec}.{f.name}: {a!r} read back, {b!r} written"


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=descriptions())
def test_any_description_survives_dumps_and_load_exactly(tmp_path, case):
    given_, plain = case
    d = description_from_dict(given_, source="script")
    _assert_plain(d)
    for sec, table in plain.items():  # stored: what Python makes of the script's values
        for key, v in table.items():
            stored = getattr(getattr(d, sec), key)
            want = tuple(v) if isinstance(v, list) else v
            assert repr(stored) == repr(want), f"{sec}.{key}: stored {stored!r}, given {given_[sec][key]!r}"
    text = dumps_description(d, header="property test")
    tomllib.loads(text)  # plain TOML, whatever the script passed
    path = tmp_path / "d.toml"
    path.write_text(text, encoding="utf-8")
    back = load_description(path)
    _assert_same(back, d)
    assert back == d


@settings(max_examples=EXAMPLES, deadline=None)
@given(case=descriptions(), kind=st.sampled_from(FLOAT_KINDS), e_pa=_real(1e9, 1e11), zeta=_real(0.0, 0.5))
def test_copies_made_with_numpy_values_write_plain_toml(case, kind, e_pa, zeta):
    """The ``with_*`` copies (what calibration and scripts use) store plain values too."""
    _, plain = case
    if "sleeve_positions_m" in plain["tube"]:
        d = description_from_dict(plain).with_tube(youngs_modulus_pa=kind(e_pa),
                                                   sleeve_positions_m=np.asarray(plain["tube"]["sleeve_positions_m"]))
    else:
        d = description_from_dict(case[0]).with_tube(youngs_modulus_pa=kind(e_pa))
    d = d.with_damping_ratio(np.float32(zeta))
    _assert_plain(d)
    assert d.tube.youngs_modulus_pa == np.asarray(kind(e_pa)).item()
    assert d.damping.modal_damping_ratio == np.float32(zeta).item()
    _assert_same(description_from_dict(tomllib.loads(dumps_description(d))), d)
