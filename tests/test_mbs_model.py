"""Checks of the Exudyn multibody model against independent references.

References: scipy eigenvalues of the fem structure (not the multibody model), the
closed-form inertia of a rigid body rotated by the rotor angle, the trapezoidal rule's
known frequency map, energy conservation of an undamped symmetric rotor, and the
Exudyn beam-element tube's own linearisation.
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import linalg

from physical_description import default_description
from linear_models.fem import structure_matrices
from mbs_models import exudyn_model as em

ROOT = Path(__file__).resolve().parents[1]

# (a) the tip zero-crossing frequency vs the trapezoidal rule's exact discrete frequency
# (2/h) atan(omega h / 2): linear interpolation of crossings and the 1e-6 m amplitude leave
# errors ~1e-9; 1e-7 still catches any modelling change (dJ, sign, mass) by orders.
DISCRETE_FREQ_RTOL = 1e-7
# (a) against the continuous 19.75 Hz: the trapezoidal period error (omega h)^2 / 12 is
# 2.1e-5 at 400 steps per period of f1.
FREQ_RTOL = 5e-5
# the default description is calibrated to f1 = 19.75 Hz; 1e-6 allows for the rounding of
# its stored wall thickness.
DEFAULT_F1_RTOL = 1e-6
# (b) the projected mass matrix is exact up to round-off of the SVD null space.
MASS_ATOL_KG = 1e-10
# (b) relative part for the kg-size entries (numpy's default rtol, formerly implicit).
MASS_RTOL = 1e-7
STIFFNESS_RTOL = 1e-9
# locked rotor: Exudyn's K and B equal the fem ones up to round-off, relative to max |entry|.
LOCKED_ATOL_REL = 1e-9
# locked rotor: relative part for the damping entries (numpy's default rtol, formerly implicit).
LOCKED_DAMPING_RTOL = 1e-7
# T_P = pi / omega computed the same way: a few ulp.
PERIOD_RTOL = 1e-15
# step * steps_per_period = T_P: one division and one multiplication, a few ulp.
STEP_PRODUCT_RTOL = 1e-14
# stroboscopic sample times k T_P: accumulated round-off of the time grid.
SAMPLE_TIME_RTOL = 1e-12
# states mapped back from Exudyn coordinates: round-off of the linear map, relative part
# (numpy's default rtol, formerly implicit) and absolute parts for y (m) and y' (m/s).
MAPPED_STATE_RTOL = 1e-7
MAPPED_DISPLACEMENT_ATOL_M = 1e-15
MAPPED_VELOCITY_ATOL_M_S = 1e-13
# beam-element tube: M and K assembled symmetric, exact up to round-off (relative part is
# numpy's default rtol for M, formerly implicit); K's entries are up to ~1e6 N/m.
BEAM_MASS_SYM_ATOL = 1e-12
BEAM_MASS_SYM_RTOL = 1e-7
BEAM_STIFFNESS_SYM_RTOL = 1e-9
BEAM_STIFFNESS_SYM_ATOL = 1e-6
# beam-element tube has no section damping: only round-off may remain.
BEAM_DAMPING_ATOL = 1e-12
# (c) energy of an undamped dJ = 0 system: the trapezoidal rule conserves it up to an
# O((omega h)^2) oscillation (rotor coordinates live in the spinning frame): measured
# 1.7e-4 at 200 steps per T_P; bound it by 5e-4.
ENERGY_OSCILLATION_RTOL = 5e-4
# (c) the secular drift: an exponent bias of 1e-4 1/s (ten times below the 1e-3 1/s
# identification target) would change the energy by 2e-4 T_P per period.
EXPONENT_BIAS_LIMIT_PER_S = 1e-4
# forward-whirl response at 2500 rpm vs the closed-form gyroscopic model: phase error of
# the trapezoidal rule omega t (omega h)^2 / 12 ~ 1e-4 over the run; a wrong sign or size
# of J_e omega gives O(1) deviations.
WHIRL_RTOL = 2e-3
# the spin is driven by a velocity constraint: psi - psi0 - omega t stays at round-off.
SPIN_ATOL_RAD = 1e-9
# beam-element tube: shear flexibility and rotary inertia put its f1 below
# Euler-Bernoulli by ~0.5 %, the coarse mesh above by ~1 %; 3 % catches unit or section errors.
BEAM_F1_RTOL = 0.03
# beam-element tube: time integration vs its own linearisation (same model), both
# through the trapezoidal frequency map, started in its exact mode 1: measured 8e-10.
BEAM_DISCRETE_FREQ_RTOL = 1e-7


def _zero_crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    idx = np.nonzero((x[:-1] > 0.0) & (x[1:] <= 0.0))[0]
    tz = t[idx] + (t[idx + 1] - t[idx]) * x[idx] / (x[idx] - x[idx + 1])
    return (len(tz) - 1) / (tz[-1] - tz[0])


def _trapezoidal_freq_hz(f_hz: float, h: float) -> float:
    return 2.0 / h * math.atan(2.0 * math.pi * f_hz * h / 2.0) / (2.0 * math.pi)


@pytest.fixture(scope="module")
def undamped_symmetric():
    return default_description().with_damping_ratio(0.0).with_asymmetry_factor(0.0)


def test_speed_must_be_positive():
    desc = default_description()
    for bad in (0.0, -100.0, float("nan")):
        with pytest.raises(ValueError, match="speed_rpm"):
            em.simulate(desc, bad, em.TimeGrid(duration_s=0.1, steps_per_period=10))
        with pytest.raises(ValueError, match="speed_rpm"):
            em.build_model(desc, bad)


def test_first_natural_frequency_at_rest(undamped_symmetric):
    """(a) free vibration of the tip at ~zero speed gives the fem f1 = 19.75 Hz."""
    desc = undamped_symmetric
    s = structure_matrices(desc)
    lam, phi = linalg.eigh(s.stiffness, s.mass)
    f1 = math.sqrt(lam[0]) / (2 * math.pi)
    mode = phi[:, 0] / np.max(np.abs(phi[:, 0])) * 1e-6
    h = 1.0 / f1 / 400
    r = em.simulate(desc, 0.01, em.TimeGrid(duration_s=30.0 / f1, step_s=h, sample="every_step"),
                    initial_beam_state=(mode, 0 * mode))
    assert r.success, r.message
    tip = r.tip_displacement_m
    plane = int(np.argmax(np.abs(tip[0])))
    fm = _zero_crossing_frequency(r.tip_times_s, tip[:, plane])
    np.testing.assert_allclose(fm, _trapezoidal_freq_hz(f1, r.step_s), rtol=DISCRETE_FREQ_RTOL,
                               err_msg="MBS f1 differs from the trapezoidal image of the fem f1")
    np.testing.assert_allclose(fm, f1, rtol=FREQ_RTOL, err_msg="MBS f1 differs from the fem f1")
    np.testing.assert_allclose(f1, 19.75, rtol=DEFAULT_F1_RTOL,
                               err_msg="default description no longer at 19.75 Hz")


@pytest.mark.parametrize("psi", [0.0, 0.4, 1.3, 2.9])
def test_mass_matrix_rotates_with_rotor_angle(psi):
    """(b) Exudyn's mass matrix on the beam coordinates is M + dJ [[c2, s2], [s2, -c2]] on (v', w')."""
    desc = default_description()
    s = structure_matrices(desc)
    lin = em.linearized_beam_system(desc, rotor_angle_rad=psi, speed_rpm=1000.0)
    expected = s.mass.copy()
    i, j = s.dofs.tip_slopes
    dj = desc.rotor.inertia_asymmetry_kg_m2
    c2, s2 = math.cos(2 * psi), math.sin(2 * psi)
    expected[np.ix_([i, j], [i, j])] += dj * np.array([[c2, s2], [s2, -c2]])
    np.testing.assert_allclose(lin.mass, expected, rtol=MASS_RTOL, atol=MASS_ATOL_KG,
                               err_msg=f"MBS mass matrix at rotor angle {psi} rad")


def test_locked_rotor_linearization_is_the_structure():
    desc = default_description()
    s = structure_matrices(desc)
    lin = em.linearized_beam_system(desc, rotor_angle_rad=0.0, speed_rpm=None)
    np.testing.assert_allclose(lin.stiffness, s.stiffness, rtol=STIFFNESS_RTOL,
                               atol=LOCKED_ATOL_REL * np.abs(s.stiffness).max(),
                               err_msg="MBS stiffness with locked rotor")
    np.testing.assert_allclose(lin.damping, s.damping, rtol=LOCKED_DAMPING_RTOL,
                               atol=LOCKED_ATOL_REL * np.abs(s.damping).max(),
                               err_msg="MBS damping with locked rotor")


def test_energy_conserved_without_damping(undamped_symmetric):
    """(c) zeta = 0, dJ = 0 at speed: no numerical damping over 100 periods."""
    desc = undamped_symmetric
    s = structure_matrices(desc)
    tp = math.pi / em.speed_rad_s(1125.0)
    r = em.simulate(desc, 1125.0, em.TimeGrid(duration_s=100 * tp, steps_per_period=200))
    assert r.success, r.message
    y, v = r.displacements, r.velocities
    e = 0.5 * np.einsum("ij,jk,ik->i", v, s.mass, v) + 0.5 * np.einsum("ij,jk,ik->i", y, s.stiffness, y)
    np.testing.assert_array_less(np.abs(e / e[0] - 1.0), ENERGY_OSCILLATION_RTOL,
                                 err_msg="energy oscillation too large")
    drift = np.polyfit(np.arange(e.size), np.log(e), 1)[0]  # per period
    assert abs(drift) < 2 * EXPONENT_BIAS_LIMIT_PER_S * r.parameter_period_s, (
        f"energy drift {drift:.3g} per period: numerical damping / growth"
    )


def test_forward_whirl_follows_closed_form_gyroscopic_model(undamped_symmetric):
    """dJ = 0: Exudyn's rigid-body gyroscopics equal G = J_e omega [[0, 1], [-1, 0]] on (v', w').

    The eigenvalues of (M, G, K) do not depend on the sign of G (mirror symmetry), the
    eigenvectors do: start in one whirl mode of the closed-form model and compare the
    whole state history with its exact solution.
    """
    desc = undamped_symmetric
    rpm = 2500.0
    om = em.speed_rad_s(rpm)
    s = structure_matrices(desc)
    n = s.mass.shape[0]
    i, j = s.dofs.tip_slopes
    g = np.zeros((n, n))
    g[np.ix_([i, j], [i, j])] = desc.rotor.polar_inertia_kg_m2 * om * np.array([[0.0, 1.0], [-1.0, 0.0]])
    minv = np.linalg.inv(s.mass)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ s.stiffness, -minv @ g]])
    lam, vec = np.linalg.eig(a)
    for k in (int(np.argmin(np.where(lam.imag > 0, lam.imag, np.inf))),  # lowest whirl
              int(np.argsort(np.where(lam.imag > 0, lam.imag, np.inf))[1])):  # its partner
        x0 = vec[:, k].real
        x0 = x0 / np.max(np.abs(x0[:n])) * 1e-6
        tp = math.pi / om
        r = em.simulate(desc, rpm, em.TimeGrid(duration_s=60 * tp, steps_per_period=400),
                        initial_beam_state=(x0[:n], x0[n:]))
        assert r.success, r.message
        exact = np.array([(linalg.expm(a * t) @ x0) for t in r.times_s])
        scale = np.max(np.abs(exact), axis=0)
        err = np.max(np.abs(r.states - exact) / np.where(scale > 0, scale, 1.0)[None, :][:, :], axis=0)
        np.testing.assert_array_less(err[[*s.dofs.tip_displacements, *s.dofs.tip_slopes]], WHIRL_RTOL,
                                     err_msg=f"whirl mode at {lam[k].imag / (2 * math.pi):.3f} Hz")


def test_stroboscopic_sampling_and_mapping():
    desc = default_description()
    y0, yd0 = em.default_perturbation(desc)
    r = em.simulate(desc, 1500.0, em.TimeGrid(duration_s=0.2, step_s=1e-4), initial_beam_state=(y0, yd0))
    assert r.success, r.message
    tp = math.pi / em.speed_rad_s(1500.0)
    np.testing.assert_allclose(r.parameter_period_s, tp, rtol=PERIOD_RTOL, err_msg="T_P")
    np.testing.assert_allclose(r.step_s * r.steps_per_period, tp, rtol=STEP_PRODUCT_RTOL,
                               err_msg="step divides T_P")
    np.testing.assert_allclose(r.times_s, tp * np.arange(r.times_s.size), rtol=SAMPLE_TIME_RTOL,
                               err_msg="sample times")
    np.testing.assert_allclose(r.displacements[0], y0, rtol=MAPPED_STATE_RTOL, atol=MAPPED_DISPLACEMENT_ATOL_M,
                               err_msg="initial y mapped back")
    np.testing.assert_allclose(r.velocities[0], yd0, rtol=MAPPED_STATE_RTOL, atol=MAPPED_VELOCITY_ATOL_M_S,
                               err_msg="initial y' mapped back")
    # tip sensor (global y, z displacement of the tip node) equals beam (v, w) at the tip
    iv, iw = r.labels.index("v@3.80"), r.labels.index("w@3.80")
    k = r.steps_per_period
    np.testing.assert_allclose(r.tip_displacement_m[::k][: r.times_s.size], r.displacements[:, [iv, iw]],
                               rtol=MAPPED_STATE_RTOL, atol=MAPPED_DISPLACEMENT_ATOL_M,
                               err_msg="tip sensor vs mapped beam coordinates")
    assert r.spin_angle_error_rad < SPIN_ATOL_RAD, r.spin_angle_error_rad
    json.dumps(r.to_dict())


def test_diverging_simulation_raises():
    desc = default_description()
    hard = em.SolverSettings(max_newton_iterations=1, use_modified_newton=False,
                             newton_relative_tolerance=1e-16, newton_absolute_tolerance=1e-20)
    with pytest.raises(em.SimulationError, match=r"speed_rpm = 1125.*t = "):
        em.simulate(desc, 1125.0, em.TimeGrid(duration_s=0.05, steps_per_period=100), em.ModelOptions(solver=hard))
    grid, low_limit = em.TimeGrid(duration_s=0.05, steps_per_period=50), em.ModelOptions(growth_limit=0.1)
    with pytest.raises(em.SimulationError, match="amplitude grew"):
        em.simulate(desc, 1125.0, grid, low_limit)
    r = em.simulate(desc, 1125.0, grid, low_limit, raise_on_failure=False)
    assert not r.success and "amplitude" in r.message


@pytest.mark.parametrize("grid, match", [
    (dict(duration_s=0.1), "exactly one of step_s and steps_per_period"),
    (dict(duration_s=0.1, step_s=1e-3, steps_per_period=10), "exactly one of step_s and steps_per_period"),
    (dict(duration_s=0.1, steps_per_period=2.5), "steps_per_period = 2.5"),
    (dict(duration_s=0.1, steps_per_period=True), "steps_per_period = True"),
    (dict(duration_s=0.1, step_s=-1e-3), "step_s = -0.001"),
    (dict(duration_s=float("inf"), steps_per_period=10), "duration_s = inf"),
    (dict(duration_s=0.1, steps_per_period=10, sample="daily"), "sample = 'daily'"),
    (dict(duration_s=0.1, steps_per_period=10, sample="every_step", store_every_step=False),
     "store_every_step = False with sample = 'every_step'"),
])
def test_time_grid_names_the_bad_field(grid, match):
    with pytest.raises(em.ModelInputError, match=match):
        em.TimeGrid(**grid)


@pytest.mark.parametrize("options, match", [
    (dict(tube="shell"), "tube = 'shell'"),
    (dict(n_elements=0), "n_elements = 0"),
    (dict(n_elements=2.0), "n_elements = 2.0"),
    (dict(lateral_dashpot_n_s_m=-1.0), "lateral_dashpot_n_s_m = -1.0"),
    (dict(growth_limit=0.0), "growth_limit = 0.0"),
    (dict(solver="fast"), "solver = 'fast'"),
])
def test_model_options_name_the_bad_field(options, match):
    with pytest.raises(em.ModelInputError, match=match):
        em.ModelOptions(**options)


def test_model_options_pick_the_solver_of_the_tube():
    assert em.ModelOptions().solver_settings() == em.SolverSettings()
    assert em.ModelOptions(tube=em.TUBE_BEAM_ELEMENTS).solver_settings() == em.BEAM_ELEMENT_SOLVER
    own = em.SolverSettings(max_newton_iterations=7)
    assert em.ModelOptions(tube=em.TUBE_BEAM_ELEMENTS, solver=own).solver_settings() is own


def test_a_layout_built_once_gives_the_same_run_and_must_match():
    """A layout built once per description runs bit for bit like one built per run, and a layout
    of another description or tube is an error (it would silently build another model)."""
    desc = default_description()
    opt = em.ModelOptions()
    layout = opt.layout_for(desc)
    grid = em.TimeGrid(duration_s=3 * math.pi / em.speed_rad_s(1125.0), steps_per_period=50, store_every_step=False)
    y0 = em.default_perturbation(desc, 1e-6, seed=2, layout=layout)
    np.testing.assert_array_equal(y0[0], em.default_perturbation(desc, 1e-6, seed=2)[0],
                                  err_msg="perturbation from the layout's DOF map differs")
    reused = em.simulate(desc, 1125.0, grid, opt, initial_beam_state=y0, layout=layout)
    fresh = em.simulate(desc, 1125.0, grid, opt, initial_beam_state=y0)
    np.testing.assert_array_equal(reused.states, fresh.states, err_msg="a reused layout changed the run")
    other = desc.with_asymmetry_factor(0.0)
    with pytest.raises(em.ModelInputError, match="another description"):
        em.simulate(other, 1125.0, grid, opt, layout=layout)
    with pytest.raises(em.ModelInputError, match="another description"):
        em.default_perturbation(other, layout=layout)
    with pytest.raises(em.ModelInputError, match="tube = 'generic_ode2'"):
        em.simulate(desc, 1125.0, grid, em.ModelOptions(tube=em.TUBE_BEAM_ELEMENTS), layout=layout)
    beams = em.ModelOptions(tube=em.TUBE_BEAM_ELEMENTS, n_elements=6).layout_for(desc)
    with pytest.raises(em.ModelInputError, match="n_elements = 6"):
        em.simulate(desc, 1125.0, grid, em.ModelOptions(tube=em.TUBE_BEAM_ELEMENTS, n_elements=12), layout=beams)


def test_beam_element_tube_linearization():
    desc = default_description().with_asymmetry_factor(0.0)
    s = structure_matrices(desc)
    f_eb = math.sqrt(linalg.eigh(s.stiffness, s.mass, eigvals_only=True)[0]) / (2 * math.pi)
    lin = em.beam_tube_linearization(desc, 12)
    np.testing.assert_allclose(lin.mass, lin.mass.T, rtol=BEAM_MASS_SYM_RTOL, atol=BEAM_MASS_SYM_ATOL,
                               err_msg="M symmetric")
    np.testing.assert_allclose(lin.stiffness, lin.stiffness.T, rtol=BEAM_STIFFNESS_SYM_RTOL,
                               atol=BEAM_STIFFNESS_SYM_ATOL, err_msg="K symmetric")
    w = linalg.eigh(lin.stiffness, lin.mass, eigvals_only=True)
    assert w[0] > 0
    np.testing.assert_allclose(math.sqrt(w[0]) / (2 * math.pi), f_eb, rtol=BEAM_F1_RTOL,
                               err_msg="beam-element tube f1 vs Euler-Bernoulli fem")
    # the rotor's share on the tip is exactly m and J_m
    mt = linalg.eigh(lin.stiffness, lin.mass_tube, eigvals_only=True)
    assert math.sqrt(mt[0]) > math.sqrt(w[0]), "removing the rotor must raise f1"
    np.testing.assert_allclose(lin.damping, 0.0, atol=BEAM_DAMPING_ATOL, err_msg="no section damping")
    assert lin.n_dof == 4 * 13 - 6


def test_beam_element_tube_free_vibration_matches_its_linearization(undamped_symmetric):
    desc = undamped_symmetric
    n_el = 6
    lin = em.beam_tube_linearization(desc, n_el)
    w, phi = linalg.eigh(lin.stiffness, lin.mass)
    f1 = math.sqrt(w[0]) / (2 * math.pi)
    mode = phi[:, 0] / np.max(np.abs(phi[:, 0])) * 1e-6  # the tube's own mode 1, lateral coords
    h = 1.0 / f1 / 200
    r = em.simulate(desc, 0.01, em.TimeGrid(duration_s=12.0 / f1, step_s=h, sample="every_step"),
                    em.ModelOptions(tube="beam_elements", n_elements=n_el), initial_beam_state=(mode, 0 * mode))
    assert r.success, r.message
    tip = r.tip_displacement_m[:, int(np.argmax(np.abs(r.tip_displacement_m[0])))]
    fm = _zero_crossing_frequency(r.tip_times_s, tip)
    np.testing.assert_allclose(fm, _trapezoidal_freq_hz(f1, r.step_s), rtol=BEAM_DISCRETE_FREQ_RTOL,
                               err_msg="beam-element tube: time integration vs its linearisation")


def _imports(path: Path) -> list[tuple[str, str]]:
    """Every import of a source file as ``(form, dotted module name)``.

    ``import a.b`` gives ``("import", "a.b")``; ``from a import b`` gives ``("from", "a")``
    and ``("from", "a.b")`` (b may be a submodule); relative imports are resolved against
    the file's package. ``importlib.import_module("a")`` / ``__import__("a")`` with a literal
    name give ``("dynamic", "a")``. Imports inside functions count as well.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = path.parent.name
    out: list[tuple[str, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend(("import", a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = f"{pkg}.{base}" if base else pkg
            out.append(("from", base))
            out.extend(("from", f"{base}.{a.name}") for a in node.names if a.name != "*")
        elif isinstance(node, ast.Call):
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            if (name in ("import_module", "__import__") and node.args
                    and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                out.append(("dynamic", node.args[0].value))
    return out


def _imported_modules(path: Path) -> set[str]:
    """Dotted names of every module a source file imports (``from a import b`` gives ``a.b``)."""
    return {name for _, name in _imports(path)}


def _top(name: str) -> str:
    return name.split(".")[0]


def _is_fem(name: str) -> bool:
    return name == "linear_models.fem" or name.startswith("linear_models.fem.")


def _forbidden_linear(name: str) -> bool:
    """A linear_models submodule other than fem (used by mbs_models)."""
    if _top(name) != "linear_models" or name == "linear_models":
        return False  # the package name alone is judged by its import form in _mbs_violations
    return not _is_fem(name)


# top-level packages each layer must never import (docs/ARCHITECTURE.md)
LINEAR_FORBIDDEN = ("exudyn", "mbs_models", "comparisons", "matplotlib")
MBS_FORBIDDEN = ("comparisons", "matplotlib")


def _linear_violations(path: Path) -> set[str]:
    return {name for _, name in _imports(path) if _top(name) in LINEAR_FORBIDDEN}


def _mbs_violations(path: Path) -> set[str]:
    """Forbidden imports of an mbs_models file.

    Only ``import linear_models.fem`` and ``from linear_models.fem import ...`` may touch
    linear_models: a bare ``import linear_models`` or ``from linear_models import ...``
    exposes ``linear_models.rotor`` etc. through the package namespace.
    """
    bad: set[str] = set()
    for form, name in _imports(path):
        if _top(name) in MBS_FORBIDDEN or _forbidden_linear(name):
            bad.add(name)
        elif name == "linear_models":
            # "import linear_models", "from linear_models import x" or a dynamic import of it;
            # "import linear_models.fem" only yields the name "linear_models.fem"
            bad.add(f"{form} linear_models")
    return bad


_PLANTED_MBS = """\
from linear_models import rotor
import linear_models.floquet
from linear_models.fem import a
import linear_models.fem
import linear_models.fem as lf
from linear_models.fem import structure_matrices as sm
import numpy, scipy.linalg
from physical_description import Description
from . import exudyn_model
def f():
    import matplotlib.pyplot as plt
    from comparisons.harness.validation import validate
import linear_models
from linear_models import fem
from matplotlib.figure import Figure
import importlib
importlib.import_module("comparisons.cli")
"""


def test_import_rule_checker_catches_violations(tmp_path):
    """The checker flags every planted violation and nothing allowed."""
    bad = tmp_path / "mbs_models" / "x.py"
    bad.parent.mkdir()
    bad.write_text(_PLANTED_MBS)
    flagged = {m for m in _imported_modules(bad) if _forbidden_linear(m)}
    assert flagged == {"linear_models.rotor", "linear_models.floquet"}, flagged
    assert _mbs_violations(bad) == {
        "linear_models.rotor", "linear_models.floquet",
        "from linear_models", "import linear_models",
        "matplotlib.pyplot", "matplotlib.figure", "matplotlib.figure.Figure",
        "comparisons.harness.validation", "comparisons.harness.validation.validate", "comparisons.cli",
    }, sorted(_mbs_violations(bad))
    # the allowed forms alone pass
    ok = tmp_path / "mbs_models" / "ok.py"
    ok.write_text("import linear_models.fem\nimport linear_models.fem as lf\n"
                  "from linear_models.fem import structure_matrices\nfrom . import x\nimport numpy\n")
    assert _mbs_violations(ok) == set(), sorted(_mbs_violations(ok))
    lin = tmp_path / "linear_models" / "y.py"
    lin.parent.mkdir()
    lin.write_text("import numpy\nfrom scipy import linalg\nfrom .fem import a\n"
                   "def g():\n    from matplotlib import pyplot\n"
                   "import exudyn.utilities\nfrom mbs_models import exudyn_model\nimport comparisons\n")
    assert _linear_violations(lin) == {
        "matplotlib", "matplotlib.pyplot", "exudyn.utilities",
        "mbs_models", "mbs_models.exudyn_model", "comparisons",
    }, sorted(_linear_violations(lin))


def test_import_rules():
    """(d) mbs_models only uses linear_models.fem and never comparisons or matplotlib;
    linear_models never uses exudyn, mbs_models, comparisons or matplotlib."""
    mbs_files = sorted((ROOT / "mbs_models").rglob("*.py"))  # the exudyn_model package's modules too
    assert mbs_files
    for f in mbs_files:
        bad = _mbs_violations(f)
        assert not bad, f"{f.name} imports {sorted(bad)}"
    lin_files = sorted((ROOT / "linear_models").glob("*.py"))
    assert lin_files
    for f in lin_files:
        bad = _linear_violations(f)
        assert not bad, f"{f.name} imports {sorted(bad)}"
