"""Coordinate map and sensor-station interpolation of the multibody model (pure numpy, no exudyn)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from linear_models.fem import build_dof_map
from mbs_models.coordinate_map import (
    DOF_DISPLACEMENT,
    DOF_SLOPE,
    PLANE_HORIZONTAL,
    PLANE_VERTICAL,
    CoordinateMapError,
    fem_coordinate_map,
    hermite_shape_functions,
    lateral_coordinate_map,
    node_coordinate,
    station_weights,
)
from physical_description import default_description

ROOT = Path(__file__).resolve().parents[1]

# Cubic Hermite interpolation reproduces any cubic exactly; what remains is round-off of
# polynomials of O(1) size on a 3.8 m tube.
CUBIC_EXACT_ATOL = 1e-12


@pytest.fixture(scope="module")
def fem_map():
    d = default_description()
    return d, fem_coordinate_map(d, list(range(build_dof_map(d).n_nodes)))


def test_map_agrees_with_fem_dof_map(fem_map):
    """Every (plane, node, kind) sits at the fem free index; kinds and planes are explicit fields."""
    d, cmap = fem_map
    dm = build_dof_map(d)
    for p in (PLANE_HORIZONTAL, PLANE_VERTICAL):
        for node in range(dm.n_nodes):
            for ki, kind in enumerate((DOF_DISPLACEMENT, DOF_SLOPE)):
                assert cmap.index(p, node, kind) == dm.index(p, node, ki), (p, node, kind)
    assert cmap.tip_displacements == dm.tip_displacements
    assert cmap.tip_slopes == dm.tip_slopes
    assert list(cmap.displacement_dofs) == [dm.index(p, dm.tip_node, 0) for p in (0, 1)]


def test_sign_table_w_slope_is_minus_tilt_about_y():
    """A rising w(x) tilts the section by -w' about y (right-hand rule); v' is +tilt about z."""
    assert node_coordinate(PLANE_VERTICAL, DOF_SLOPE) == (4, -1.0)
    assert node_coordinate(PLANE_HORIZONTAL, DOF_SLOPE) == (5, 1.0)
    assert node_coordinate(PLANE_HORIZONTAL, DOF_DISPLACEMENT) == (1, 1.0)
    assert node_coordinate(PLANE_VERTICAL, DOF_DISPLACEMENT) == (2, 1.0)


def test_selection_places_signed_node_coordinates():
    cmap = lateral_coordinate_map([0.0, 1.0, 2.0], {0})
    s = cmap.selection(3)
    q = np.arange(18.0) + 1.0
    y = s @ q
    i = cmap.index(PLANE_VERTICAL, 2, DOF_SLOPE)
    assert y[i] == -q[6 * 2 + 4]
    assert cmap.index(PLANE_HORIZONTAL, 0, DOF_DISPLACEMENT) == -1


@pytest.mark.parametrize("x_m", [0.0, 0.37, 1.5, 2.2, 3.0, 3.41, 3.8])
@pytest.mark.parametrize("derivative", [0, 1, 2])
def test_station_weights_reproduce_a_cubic(x_m, derivative):
    """Nodal values of a cubic (zero at the sleeves) interpolate back to the cubic and its derivatives."""
    xs = np.array([0.0, 1.5, 3.0, 3.8])
    cmap = lateral_coordinate_map(list(xs), set())
    c = np.array([0.3, -1.1, 0.7, 0.2])  # w(x) = sum c_k x^k
    poly = np.polynomial.Polynomial(c)
    y = np.zeros(cmap.n_dof)
    for n, x in enumerate(xs):
        y[cmap.index(PLANE_VERTICAL, n, DOF_DISPLACEMENT)] = poly(x)
        y[cmap.index(PLANE_VERTICAL, n, DOF_SLOPE)] = poly.deriv()(x)
        y[cmap.index(PLANE_HORIZONTAL, n, DOF_DISPLACEMENT)] = 1e3  # other plane must not leak in
    w = station_weights(cmap, x_m, PLANE_VERTICAL, derivative=derivative)
    np.testing.assert_allclose(w @ y, poly.deriv(derivative)(x_m) if derivative else poly(x_m),
                               atol=CUBIC_EXACT_ATOL, err_msg=f"station at x = {x_m} m, derivative {derivative}")


def test_hermite_functions_partition_unity_and_nodal_values():
    """N1 + N3 = 1 (rigid translation); the four functions take their nodal values at the ends."""
    for xi in (0.0, 0.25, 0.6, 1.0):
        n, dn, _ = hermite_shape_functions(xi, 2.0)
        np.testing.assert_allclose(n[0] + n[2], 1.0, atol=CUBIC_EXACT_ATOL, err_msg=f"xi = {xi}")
    n0, dn0, _ = hermite_shape_functions(0.0, 2.0)
    np.testing.assert_allclose(n0, [1, 0, 0, 0], atol=CUBIC_EXACT_ATOL, err_msg="values at xi = 0")
    np.testing.assert_allclose(dn0, [0, 1, 0, 0], atol=CUBIC_EXACT_ATOL, err_msg="slopes at xi = 0")


def test_station_outside_the_tube_is_a_typed_error(fem_map):
    _, cmap = fem_map
    with pytest.raises(CoordinateMapError, match="x_m"):
        station_weights(cmap, 4.0, PLANE_HORIZONTAL)
    with pytest.raises(CoordinateMapError, match="plane"):
        station_weights(cmap, 1.0, 2)


def test_identification_imports_without_exudyn():
    """mbs_models imports exudyn lazily: the pure-numpy modules must not pull it in."""
    code = ("import sys\nimport mbs_models.identification, mbs_models.coordinate_map\n"
            "print('exudyn' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert out.stdout.strip() == "False", out.stderr
