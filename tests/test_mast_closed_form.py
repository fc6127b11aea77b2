"""The ``mast`` example against the closed-form beam and against three independent stability methods.

Frequencies: a clamped-free Euler-Bernoulli beam (EI, mass per length mu, length L) with a tip
mass M_t and a tip rotary inertia J_t. With W(x) = A cosh bx + B sinh bx + C cos bx + D sin bx,
omega^2 = EI b^4 / mu, the boundary conditions are those of a clamped root and of a free end carrying
a point mass and a rotary inertia (the two natural conditions of Hamilton's principle for the beam's
and the tip body's kinetic energy, written out here; cf. S. S. Rao, *Vibration of Continuous
Systems*, 2nd ed., Wiley 2019, the Euler-Bernoulli beam with end masses)::

    W(0) = 0,  W'(0) = 0,
    EI W''(L)  = +omega^2 J_t W'(L)       (bending moment = the tip inertia's moment),
    EI W'''(L) = -omega^2 M_t W(L)        (shear force = the tip mass's inertia force),

a homogeneous 4x4 system in (A, B, C, D) whose determinant vanishes at the natural frequencies.
The roots are found with Brent's method on b L; the determinant is divided by cosh^2(bL), which
keeps it O(1) over the first roots. Checks of the determinant itself, each row against a textbook:

* M_t = J_t = 0: the clamped-free roots b L = 1.87510407, 4.69409113 (R. D. Blevins, *Formulas for
  Natural Frequency and Mode Shape*, Table 8-1);
* J_t -> infinity, M_t = 0 (the tip's slope held, its shear free): the clamped-guided ("clamped-sliding")
  roots 2.36502037, 5.49780392 (Blevins, Table 8-1), i.e. tan bL + tanh bL = 0;
* M_t = mu L, J_t = 0: the cantilever with a tip mass equal to the beam's own. Its classical scalar
  frequency equation (the determinant expanded by hand with J_t = 0),
  1 + cos bL cosh bL + (M_t / (mu L)) bL (cos bL sinh bL - sin bL cosh bL) = 0,
  has the first root b L = 1.24792; the test solves it by brentq too and compares both.

The FE model (16 Hermite elements, consistent mass, the rotor's mass on the tip displacement and
J_m on the tip slope at rest, dJ = 0) is compared on the first :data:`N_MODES` modes per plane.

Stability at zeta = 0.5 %, f_dJ = 1 (the example's own values): the mast is isotropic, so in the
rotor frame the system is time invariant (:mod:`linear_models.rotating_frame`) and its eigenvalues
are exact; Hill (the full 64-DOF system) and Floquet (on the harness's modal basis) must agree.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from linear_models.fem import structure_matrices
from linear_models.floquet import floquet
from linear_models.hill import hill
from linear_models.mesh_policy import modal_builder
from linear_models.reduction import plane_modes
from linear_models.rotating_frame import exact_unstable_bands, rotating_frame_exponents
from linear_models.rotor import glider_system
from linear_models.stability_map import DEFAULT_EDGE_TOL_RPM
from physical_description import example_description

#: Modes per plane compared with the closed form. 16 elements converge the first four to
#: 4.0e-5 (measured: 4.1e-9, 3.8e-7, 5.4e-6, 4.0e-5); the fifth is off by 1.5e-4, beyond the
#: required 1e-4 (the closed form is the reference), so it is not claimed.
N_MODES = 4
FREQUENCY_RTOL = 1.0e-4
#: Brent's method on b L: far below the FE error.
ROOT_XTOL = 1.0e-14
#: Blevins gives the roots to 8 decimals.
TEXTBOOK_ATOL = 1.0e-8
BLEVINS_CLAMPED_FREE = (1.87510407, 4.69409113)
BLEVINS_CLAMPED_GUIDED = (2.36502037, 5.49780392)
#: "Infinite" tip rotary inertia, kg m^2, against the beam's mu L^3 ~ 6 kg m^2 (below): it holds the
#: tip's slope to ~1e-9 of b L (measured 2.36502037, 5.49780392).
HUGE_TIP_INERTIA_KG_M2 = 1.0e9
#: The tip-mass root given to 5 decimals (1.24792): half a unit of the last one.
TIP_MASS_BL = 1.24792
TIP_MASS_ATOL = 5.0e-6
#: Brent's root of the scalar frequency equation against the determinant's: both round-off.
SAME_EQUATION_ATOL = 1.0e-10
#: Leading exponent, three methods, 1/s: measured within 8e-9 of each other at 770-800 rpm
#: (Hill L = 4 on the full system, Floquet on 8 modes per plane, rotating frame exact).
EXPONENT_ATOL_1_S = 1.0e-7
#: Speeds of the exponent comparison: below, in (both flanks, peak) and above the band
#: (rotating-frame band 778.69-790.98 rpm).
SPEEDS_RPM = (770.0, 780.0, 785.0, 790.0, 800.0)
#: The exact band's edges are refined to this, rpm (far below the map's).
EDGE_TOL_RPM = 1.0e-4
#: The map refines its edges to its default tolerance (the harness's own): it is the comparison's.
EDGE_ATOL_RPM = DEFAULT_EDGE_TOL_RPM


def _frequency_determinant(bl: float, ei: float, mu: float, length: float, m_t: float, j_t: float) -> float:
    b = bl / length
    w2 = ei * b**4 / mu
    ch, sh, c, s = np.cosh(bl), np.sinh(bl), np.cos(bl), np.sin(bl)
    w = np.array([ch, sh, c, s])
    w1 = b * np.array([sh, ch, -s, c])
    w2_ = b**2 * np.array([ch, sh, -c, -s])
    w3 = b**3 * np.array([sh, ch, s, -c])
    rows = np.array([[1.0, 0.0, 1.0, 0.0],   # W(0) = 0
                     [0.0, b, 0.0, b],       # W'(0) = 0
                     ei * w2_ - w2 * j_t * w1,
                     ei * w3 + w2 * m_t * w])
    return float(np.linalg.det(rows)) / np.cosh(bl) ** 2


def _closed_form_bl(ei, mu, length, m_t, j_t, n, hi=20.0):
    grid = np.linspace(0.05, hi, 2001)  # roots ~pi apart: a step of 0.01 cannot skip a pair
    v = np.array([_frequency_determinant(x, ei, mu, length, m_t, j_t) for x in grid])
    roots = [brentq(_frequency_determinant, grid[i], grid[i + 1], args=(ei, mu, length, m_t, j_t), xtol=ROOT_XTOL)
             for i in range(grid.size - 1) if v[i] * v[i + 1] < 0.0]
    assert len(roots) >= n, roots
    return np.array(roots[:n])


def test_determinant_gives_the_textbook_clamped_free_roots():
    got = _closed_form_bl(2.5e4, 1.8, 1.5, 0.0, 0.0, 2)
    np.testing.assert_allclose(got, BLEVINS_CLAMPED_FREE, atol=TEXTBOOK_ATOL, err_msg="clamped-free b L")


def test_determinant_gives_the_textbook_clamped_guided_roots():
    got = _closed_form_bl(2.5e4, 1.8, 1.5, 0.0, HUGE_TIP_INERTIA_KG_M2, 2)
    np.testing.assert_allclose(got, BLEVINS_CLAMPED_GUIDED, atol=TEXTBOOK_ATOL, err_msg="clamped-guided b L")


def _tip_mass_equation(bl: float, ratio: float) -> float:
    c, s, ch, sh = np.cos(bl), np.sin(bl), np.cosh(bl), np.sinh(bl)
    return 1.0 + c * ch + ratio * bl * (c * sh - s * ch)


def test_determinant_gives_the_textbook_tip_mass_root():
    mu, length = 1.8, 1.5
    got = _closed_form_bl(2.5e4, mu, length, mu * length, 0.0, 1)[0]
    scalar = brentq(_tip_mass_equation, 0.5, 1.8, args=(1.0,), xtol=ROOT_XTOL)
    np.testing.assert_allclose(got, scalar, atol=SAME_EQUATION_ATOL, err_msg="determinant vs scalar equation")
    np.testing.assert_allclose(got, TIP_MASS_BL, atol=TIP_MASS_ATOL, err_msg="tip mass = beam mass: b L")


def test_mast_frequencies_at_rest_are_the_closed_form():
    """EI and mu from the description's raw values (not the tube's derived properties under test)."""
    d = example_description("mast")
    t = d.tube
    length = t.length_m
    outer, inner = t.outer_diameter_m, t.outer_diameter_m - 2.0 * t.wall_thickness_m
    ei_y = t.youngs_modulus_pa * np.pi / 64.0 * (outer**4 - inner**4)
    mu = t.density_kg_m3 * np.pi / 4.0 * (outer**2 - inner**2) + t.added_mass_kg_per_m
    m_t, j_t = d.rotor.mass_kg, d.rotor.mean_tilt_inertia_kg_m2
    pm = plane_modes(d)
    for plane, ei in enumerate((t.stiffness_factor_z * ei_y, ei_y)):
        bl = _closed_form_bl(ei, mu, length, m_t, j_t, N_MODES)
        want = (bl / length) ** 2 * np.sqrt(ei / mu) / (2.0 * np.pi)
        np.testing.assert_allclose(pm.frequencies_hz[plane][:N_MODES], want, rtol=FREQUENCY_RTOL,
                                   err_msg=f"plane {plane}: mast vs clamped-free beam with tip mass and inertia")


def test_mast_mesh_is_clamped_at_the_foot_with_16_elements():
    d = example_description("mast")
    s = structure_matrices(d)
    assert s.dofs.n_nodes == 17 and s.dofs.n_dof == 64, (s.dofs.n_nodes, s.dofs.n_dof)
    assert s.dofs.clamped_nodes == (0,) and s.dofs.sleeve_nodes == (0,), (s.dofs.clamped_nodes, s.dofs.sleeve_nodes)
    assert d.damping.modal_damping_ratio == 0.005 and d.tube.sleeve_positions_m == (), d.damping


def test_mast_exponents_hill_equal_the_rotating_frame():
    d = example_description("mast")
    st = structure_matrices(d)
    for rpm in SPEEDS_RPM[1:4]:
        exact = rotating_frame_exponents(d, rpm, structure=st).max_real_exponent
        h = hill(glider_system(d, rpm, structure=st), harmonics=4).max_real_exponent
        np.testing.assert_allclose(h, exact, atol=EXPONENT_ATOL_1_S, err_msg=f"Hill vs rotating frame at {rpm} rpm")
        assert exact > 0.0, f"{rpm} rpm is inside the band: exponent {exact}"


@pytest.mark.slow
def test_mast_exponents_floquet_on_the_modal_basis_equal_the_rotating_frame():
    d = example_description("mast")
    st = structure_matrices(d)
    b = modal_builder(d, 8, st)
    for rpm in SPEEDS_RPM:
        exact = rotating_frame_exponents(d, rpm, structure=st).max_real_exponent
        f = floquet(b(d, rpm, structure=st)).max_real_exponent
        np.testing.assert_allclose(f, exact, atol=EXPONENT_ATOL_1_S, err_msg=f"Floquet vs rotating frame at {rpm} rpm")


@pytest.mark.slow
def test_mast_band_of_the_map_is_the_rotating_frame_band():
    """The harness's map (Hill on the modal basis, fine-mesh policy) against the exact band."""
    from linear_models.mesh_policy import converged_map

    d = example_description("mast")
    exact = exact_unstable_bands(d, 700.0, 870.0, 2.0, EDGE_TOL_RPM)
    assert len(exact) == 1, exact
    red = converged_map(d, [0.005], [1.0], np.linspace(700.0, 870.0, 35))
    bands = red.map.unstable_bands_rpm[0][0]
    assert len(bands) == 1 and red.converged, (bands, red.converged)
    np.testing.assert_allclose(bands[0], exact[0], atol=EDGE_ATOL_RPM, err_msg="mast band: map vs rotating frame")
