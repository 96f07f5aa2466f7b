"""A third plant nobody here had seen, the arm's path, with references that need a phase: an H-bot XY stage
(tests/user_plants/xy_stage.py: B = M^-1 of a mass matrix coupled by the motors' unequal rotors, condition number
2.34) tracing a circle, x_d = x0 + R cos(w t) (a sine of phase pi/2 in the reference description) and
y_d = y0 + R sin(w t); its pythonfmu FMU (no units, no dependencies), the design command's command transform and
constants, the exported controller and reference, and the SSP system run through the master at 1 ms in both
orders and at the largest step the design allows; without the adaptation for comparison."""
import math
import subprocess
import tomllib

import numpy as np
import pytest

from hypersonic_cosim.builder.reference_description import load_reference
from user_plants import loop
from user_plants.xy_stage import MASS, model

OUTPUTS, COMMANDS = ("x", "y"), ("F1", "F2")
STOP, JUDGED_AFTER = 20.0, 10.0  # s
CENTRE, RADIUS, RATE = (0.15, 0.1), 0.05, 2.0  # m, m, rad/s: the circle
#: what the SSD declares for the unit-less pythonfmu plant's connectors
PLANT_UNITS = {"plant": {"x": "m", "x_dot": "m/s", "y": "m", "y_dot": "m/s", "F1": "N", "F2": "N"}}
#: ||T^T S|| <= Phi: |e_i| <= ||T^-1|| Phi / lambda_i = 0.537 x 0.014 / 7.6 [m], as the report prints
RESIDUAL_SET = 0.00099


def _description():
    return tomllib.loads((loop.HERE / "xy_stage.toml").read_text())


def test_the_stage_s_gain_is_the_inverse_of_a_coupled_mass_matrix():
    """B = M^-1 everywhere, M coupled by j1 - j2 = 1.2 kg: condition number 2.34, eigenvalues 0.123 and 0.288
    1/kg; the description's transform is M^(1/2) to 4 digits, making the law's gain the identity to 4e-4."""
    B = model((0.2, 0.1, 0.1, -0.1))[1]
    np.testing.assert_allclose(B, np.linalg.inv(MASS))
    assert np.allclose(model((0.1, -0.2, 0.05, 0.2))[1], B) and MASS[0, 1] == MASS[1, 0] == pytest.approx(1.2)
    assert np.linalg.cond(B) == pytest.approx(2.345, abs=0.001)
    np.testing.assert_allclose(np.linalg.eigvalsh(B), (0.1230, 0.2884), atol=1e-4)
    T = np.array(_description()["design"]["command_transform"])
    np.testing.assert_allclose(np.linalg.eigvalsh(T.T @ B @ T), (1.0, 1.0), atol=4e-4)


def test_the_reference_is_the_circle_with_a_cosine_of_phase_pi_over_2():
    """x_d's term is a sine of phase pi/2: with y_d the two trace the circle from (x0 + R, y0), counter-clockwise,
    with their derivatives; sup |x_d''| = sup |y_d''| = R w^2, the description's reference_bound."""
    x_d, y_d = (c.signal for c in load_reference(loop.HERE / "xy_stage_reference.toml").channels)
    for t in np.linspace(0.0, 2 * math.pi / RATE, 13):
        (x, x1, x2), (y, y1, y2) = x_d.values(t), y_d.values(t)
        angle = RATE * t
        np.testing.assert_allclose((x, y), (CENTRE[0] + RADIUS * math.cos(angle), CENTRE[1] + RADIUS * math.sin(angle)),
                                   atol=1e-12)
        np.testing.assert_allclose((x1, y1), RADIUS * RATE * np.array([-math.sin(angle), math.cos(angle)]), atol=1e-12)
        np.testing.assert_allclose((x2, y2), -RATE**2 * np.array([x - CENTRE[0], y - CENTRE[1]]), atol=1e-12)
    assert _description()["plant"]["reference_bound"] == [RADIUS * RATE**2] * 2


def _design(path, *options):
    done = subprocess.run([str(loop.BIN / "hypersonic-cosim"), "design", str(path), *options], capture_output=True,
                          text=True, timeout=120)
    return done.returncode, done.stdout + done.stderr


def test_the_design_command_proposes_the_description_s_constants():
    """The description holds what `design --step 0.001 --algorithm jacobi` proposes with its transform: every
    constant ok, the residual set 0.00099 m, 2.11 ms Gauss-Seidel allowed."""
    code, report = _design(loop.HERE / "xy_stage.toml", "--step", "0.001", "--algorithm", "jacobi")
    assert code == 0, report
    assert "breaks" not in report and "warning" not in report
    design = _description()["design"]
    proposed = dict(line.split(" = ") for line in report.split("[design] proposed")[1].splitlines()[1:] if line)
    for key in ("b", "eps_mu", "delta_mu", "Delta", "mu_initial", "Phi"):
        assert float(proposed[key]) == design[key], key
    assert proposed["lambda"] == "[7.6, 7.6]" and design["lambda"] == [7.6, 7.6]
    assert proposed["f_nodes"] == "[1, 3, 1, 3]" and proposed["mu_nodes"] == "[1, 1, 1, 1]"
    assert "|e_x| <= ||T^-1|| Phi / lambda^1 = 0.0009891 [m]" in report
    assert "|e_y| <= ||T^-1|| Phi / lambda^1 = 0.0009891 [m]" in report
    assert "allow steps up to 2.11 ms gauss-seidel, 1.06 ms jacobi" in report


def test_without_a_transform_the_design_gives_the_description_s(tmp_path):
    """A condition number of 2.34 is past what the theorem covers: without command_transform the report says
    eps_mu breaks and proposes M^(1/2), the description's transform."""
    text = (loop.HERE / "xy_stage.toml").read_text()
    start = text.index("command_transform =")
    (tmp_path / "stage.toml").write_text(text[:start] + text[text.index("\n", start) + 1:])
    (tmp_path / "xy_stage.py").write_text((loop.HERE / "xy_stage.py").read_text())
    code, report = _design(tmp_path / "stage.toml", "--step", "0.001", "--algorithm", "jacobi")
    assert code == 1
    assert "condition number 2.35" in report and "b > 2 (delta_mu + eps_mu) + Delta cannot hold" in report
    assert f"with command_transform = {_description()['design']['command_transform']}" in report


@pytest.fixture(scope="module")
def stage_system(tmp_path_factory):
    return loop.user_system(tmp_path_factory.mktemp("stage"), "Stage", ("xy_stage_fmu.py", ["xy_stage.py"]),
                            ("xy_stage.toml", "xy_stage_reference.toml"), {"x": 2, "y": 2},
                            ("x", "x_dot", "y", "y_dot"), COMMANDS, PLANT_UNITS, STOP)


#: (step [s], order, adaptation): measured errors |e_x|, |e_y| [m] and step-to-step changes of F1, F2 [N] after
#: 10 s of 20
RUNS = {
    "1 ms Gauss-Seidel": (0.001, "gauss-seidel", True, (0.000555, 0.000543), (0.0160, 0.00486)),
    "1 ms Jacobi": (0.001, "jacobi", True, (0.000557, 0.000544), (0.0160, 0.00487)),
    "2 ms Gauss-Seidel (the largest the design allows)": (0.002, "gauss-seidel", True, (0.000555, 0.000543),
                                                           (0.0321, 0.00973)),
    "1 ms Gauss-Seidel, no adaptation": (0.001, "gauss-seidel", False, (0.00173, 0.00145), (0.0159, 0.0148)),
}


@pytest.mark.parametrize("case", RUNS)
def test_the_stage_traces_its_circle_through_the_master(stage_system, case):
    """Inside the residual set 0.00099 m with the adaptation, in both orders and at the largest step; without it
    both errors leave it (1.75 and 1.47 times it); never on a force limit. Pinned to 10 %."""
    errors = loop.check_run(stage_system, RUNS[case], OUTPUTS, COMMANDS, JUDGED_AFTER, RESIDUAL_SET, f"{case} (N)")
    assert (errors > RESIDUAL_SET).all() == (not RUNS[case][2])  # without adaptation both leave it
