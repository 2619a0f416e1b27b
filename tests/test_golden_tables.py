"""Golden values: every Est.* and Est. number of the paper's Tables 1-3.

Printed values are rounded to 0.01 deg / 0.01 mm; ours must lie within
0.006 of each. Robots come from the bundled parameter files; both solvers are
held to the same numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from snake_statics_core import SolverOptions, make_load, solve, tip_pose
from snake_statics_core.io import load_robot_params

from .conftest import CEILING, GROUND, config

TOL_DEG = 0.006
TOL_MM = 0.006
SOLVERS = ("newton", "gauss_seidel")

PLANAR_T = (0.0, 2.4, 0.0, 5.1)      # Section 4.1.1
SPATIAL_T = (3.7, 2.4, 1.8, 5.1)     # Section 4.1.2

# Rows of Tables 1 and 2: theta_1, theta_2, theta_3, theta_4, theta_5 [deg], x, y, z [mm].
TABLE1 = {
    # Table 1, column Est.* (no gravity; same for all materials and mountings)
    ("est_star",): (28.99, 28.99, 28.99, 28.99, 28.99, 47.04, 0.00, 14.85),
    ("ground", "abs"): (31.91, 31.22, 30.28, 29.51, 29.10, 46.23, 0.00, 10.19),        # Table 1, G-M, ABS Est.
    ("ground", "aluminium"): (36.57, 34.61, 32.08, 30.14, 29.21, 44.16, 0.00, 3.45),   # Table 1, G-M, Aluminum Est.
    ("ground", "titanium"): (41.46, 37.93, 33.59, 30.54, 29.24, 41.26, 0.00, -2.67),   # Table 1, G-M, Titanium Est.
    ("ground", "steel"): (50.44, 43.26, 35.35, 30.62, 29.11, 34.98, 0.00, -11.45),     # Table 1, G-M, Steel Est.
    ("ceiling", "abs"): (26.22, 26.80, 27.65, 28.41, 28.86, 47.39, 0.00, 19.55),       # Table 1, C-M, ABS Est.
    ("ceiling", "aluminium"): (22.31, 23.62, 25.58, 27.43, 28.62, 47.05, 0.00, 26.54), # Table 1, C-M, Aluminum Est.
    ("ceiling", "titanium"): (18.79, 20.65, 23.52, 26.39, 28.34, 45.78, 0.00, 33.12),  # Table 1, C-M, Titanium Est.
    ("ceiling", "steel"): (13.56, 16.04, 20.10, 24.50, 27.80, 41.94, 0.00, 43.11),     # Table 1, C-M, Steel Est.
}
TABLE2 = {
    # Table 2, column Est.* (no gravity)
    ("est_star",): (10.58, 15.48, 10.58, 15.48, 10.58, 18.56, -18.47, 64.41),
    ("ground", "abs"): (11.08, 15.88, 10.85, 15.63, 10.62, 19.13, -18.82, 64.03),      # Table 2, G-M, ABS Est.
    ("ground", "aluminium"): (11.92, 16.54, 11.29, 15.87, 10.68, 20.09, -19.37, 63.37), # Table 2, G-M, Aluminum Est.
    ("ground", "titanium"): (12.94, 17.28, 11.82, 16.14, 10.75, 21.23, -19.99, 62.58),  # Table 2, G-M, Titanium Est.
    ("ground", "steel"): (15.40, 18.89, 13.08, 16.71, 10.91, 23.88, -21.30, 60.60),     # Table 2, G-M, Steel Est.
    ("ceiling", "abs"): (10.12, 15.09, 10.33, 15.33, 10.55, 18.02, -18.14, 64.76),      # Table 2, C-M, ABS Est.
    ("ceiling", "aluminium"): (9.47, 14.51, 9.98, 15.11, 10.50, 17.24, -17.64, 65.25),  # Table 2, C-M, Aluminum Est.
    ("ceiling", "titanium"): (8.84, 13.94, 9.63, 14.88, 10.45, 16.48, -17.13, 65.72),   # Table 2, C-M, Titanium Est.
    ("ceiling", "steel"): (7.77, 12.90, 9.03, 14.47, 10.36, 15.17, -16.20, 66.50),      # Table 2, C-M, Steel Est.
}
# Table 3 rows: theta_2, theta_4, theta_6, theta_8, theta_10 [deg], x, y, z [mm]; odd joints 0.
TABLE3 = {
    ((0.98, 0.98, 0.98, 1.96), "est_star"): (8.97, 8.97, 8.97, 8.97, 8.97, 0.00, -56.74, 145.50),    # Table 3, Est*.1
    ((0.98, 0.98, 0.98, 1.96), "ground"): (27.17, 23.42, 18.07, 13.23, 10.06, 0.00, -106.23, 86.79), # Table 3, G-M Est.1
    ((0.98, 0.98, 0.98, 1.96), "ceiling"): (4.16, 4.85, 6.02, 7.38, 8.53, 0.00, -35.87, 155.18),    # Table 3, C-M Est.1
    ((0.98, 0.98, 0.98, 2.94), "est_star"): (14.97, 14.97, 14.97, 14.97, 14.97, 0.00, -84.84, 118.86),  # Table 3, Est*.2
    ((0.98, 0.98, 0.98, 2.94), "ground"): (31.35, 27.82, 22.85, 18.54, 15.86, 0.00, -109.29, 58.21), # Table 3, G-M Est.2
    ((0.98, 0.98, 0.98, 2.94), "ceiling"): (7.87, 8.94, 10.72, 12.72, 14.35, 0.00, -60.93, 140.94),  # Table 3, C-M Est.2
    ((0.98, 0.98, 0.98, 3.92), "est_star"): (19.25, 19.25, 19.25, 19.25, 19.25, 0.00, -97.22, 95.18),   # Table 3, Est*.3
    ((0.98, 0.98, 0.98, 3.92), "ground"): (33.53, 30.33, 25.90, 22.16, 19.96, 0.00, -106.43, 41.70), # Table 3, G-M Est.3
    ((0.98, 0.98, 0.98, 3.92), "ceiling"): (11.16, 12.44, 14.53, 16.80, 18.58, 0.00, -77.57, 124.64), # Table 3, C-M Est.3
}
MATERIALS = ("abs", "aluminium", "titanium", "steel")


def _ours(params, tensions, orientation, gravity, solver):
    res = solve(params, make_load(params, tensions, orientation, gravity=gravity), SolverOptions(solver=solver))
    assert res.converged, res.message
    tip, _ = tip_pose(params, res.theta)
    return np.degrees(res.theta), 1000.0 * tip


def _check(theta_deg, tip_mm, printed):
    printed = np.asarray(printed)
    np.testing.assert_allclose(theta_deg, printed[:-3], rtol=0, atol=TOL_DEG)
    np.testing.assert_allclose(tip_mm, printed[-3:], rtol=0, atol=TOL_MM)


def _sim_cases(table, kind):
    for key in table:
        if key == ("est_star",):
            for mount, q in (("ground", GROUND), ("ceiling", CEILING)):
                for mat in MATERIALS:
                    yield pytest.param(f"sim_{kind}_{mat}", q, False, table[key], id=f"est_star-{mount}-{mat}")
        else:
            mount, mat = key
            yield pytest.param(f"sim_{kind}_{mat}", GROUND if mount == "ground" else CEILING, True,
                               table[key], id=f"est-{mount}-{mat}")


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("robot,orientation,gravity,printed", list(_sim_cases(TABLE1, "planar")))
def test_table1(robot, orientation, gravity, printed, solver):
    params = load_robot_params(config(robot))
    _check(*_ours(params, PLANAR_T, orientation, gravity, solver), printed)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("robot,orientation,gravity,printed", list(_sim_cases(TABLE2, "spatial")))
def test_table2(robot, orientation, gravity, printed, solver):
    params = load_robot_params(config(robot))
    _check(*_ours(params, SPATIAL_T, orientation, gravity, solver), printed)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("tensions,column", list(TABLE3))
def test_table3(experiment_robot, tensions, column, solver):
    orientation = CEILING if column == "ceiling" else GROUND
    theta, tip = _ours(experiment_robot, tensions, orientation, column != "est_star", solver)
    np.testing.assert_allclose(theta[0::2], 0.0, atol=1e-9)        # odd joints stay straight
    _check(theta[1::2], tip, TABLE3[(tensions, column)])


def test_table3_summary_errors():
    """Section 4.2.1: mean total-bending and tip errors against Table 3's measurements."""
    from snake_statics_core.app.reproduce import table3_errors
    err = table3_errors()
    # Section 4.2.1, paragraph under Table 3 (the paper rounds its own estimates first,
    # so agreement is to about 0.01):
    assert err["ground"]["bending_est"] == pytest.approx(0.72, abs=0.01)
    assert err["ceiling"]["bending_est"] == pytest.approx(1.28, abs=0.01)
    assert err["ground"]["bending_est_star"] == pytest.approx(40.71, abs=0.01)
    assert err["ceiling"]["bending_est_star"] == pytest.approx(19.23, abs=0.015)
    assert err["ground"]["tip_est"] == pytest.approx(1.67, abs=0.01)
    assert err["ceiling"]["tip_est"] == pytest.approx(2.69, abs=0.01)
    assert err["ground"]["tip_est_star"] == pytest.approx(67.04, abs=0.01)
    assert err["ceiling"]["tip_est_star"] == pytest.approx(29.12, abs=0.01)


def test_table4_errors_bound_our_estimates():
    """Table 4 (positions unpublished): | |Est - Est*| - err(Est*) | <= err(Est), every payload and mounting."""
    from snake_statics_core.app.reproduce import table4_consistency
    rows = table4_consistency()
    assert len(rows) == 18
    for r in rows:
        assert r["slack_mm"] >= 0.0, r


def test_reproduce_states_the_headline(capsys):
    from snake_statics_core.cli.parser import main
    assert main(["reproduce"]) == 0
    out = capsys.readouterr().out
    assert "91.5%" in out and "holds for 18 of 18 payloads" in out


def _all_golden_cases():
    for kind, tensions in (("planar", PLANAR_T), ("spatial", SPATIAL_T)):
        for mat in MATERIALS:
            for q in (GROUND, CEILING):
                for gravity in (True, False):
                    yield f"sim_{kind}_{mat}", tensions, q, gravity
    for tensions, column in TABLE3:
        yield "experiment_12link", tensions, CEILING if column == "ceiling" else GROUND, column != "est_star"


def test_both_solvers_agree_on_every_golden_case():
    """Newton and the paper's Gauss-Seidel land on the same angles, to 1e-9 rad."""
    for robot, tensions, q, gravity in _all_golden_cases():
        params = load_robot_params(config(robot))
        load = make_load(params, tensions, q, gravity=gravity)
        a, b = solve(params, load, SolverOptions(solver="newton")), solve(params, load, SolverOptions(solver="gauss_seidel"))
        assert a.converged and b.converged
        np.testing.assert_allclose(a.theta, b.theta, atol=1e-9, rtol=0, err_msg=f"{robot} {tensions} {q}")
