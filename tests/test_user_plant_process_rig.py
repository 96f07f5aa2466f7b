"""A second plant nobody here had seen, the arm's path: a process rig of three outputs of mixed relative degrees,
r = (1, 2, 3), and mixed units (a tank's level in m, its pump's flow in m3/s; a cart in m, its force in N; a
turntable in rad, its motor's voltage in V) with a non-diagonal B (tests/user_plants/process_rig.py), its
pythonfmu FMU (no units, no dependencies; theta'' computed from the motor's current, since the controller of an
r = 3 output reads it), the design command's proposal, the exported controller and reference, and the SSP system
run through the master at 1 ms in both orders and at the largest step the design allows; without the adaptation
for comparison."""
import subprocess
import tomllib

import numpy as np
import pytest

from hypersonic_cosim.builder.reference_description import load_reference
from user_plants import loop
from user_plants.process_rig import model

OUTPUTS, COMMANDS = ("h", "x", "theta"), ("q", "F", "V")
MEASURED = ("h", "x", "x_dot", "theta", "theta_dot", "theta_ddot")  # y_i .. y_i^(r_i - 1): the network inputs
STOP, JUDGED_AFTER = 20.0, 10.0  # s
#: what the SSD declares for the unit-less pythonfmu plant's connectors
PLANT_UNITS = {"plant": {"h": "m", "x": "m", "x_dot": "m/s", "theta": "rad", "theta_dot": "rad/s",
                         "theta_ddot": "rad/s2", "q": "m3/s", "F": "N", "V": "V"}}
#: ||S|| <= Phi: |e_i| <= Phi / lambda_i^(r_i - 1) [m, m, rad] (no command transform), as the report prints
RESIDUAL_SET = (0.013, 0.005, 0.0045)


def _description():
    return tomllib.loads((loop.HERE / "process_rig.toml").read_text())


def test_the_rig_s_gain_is_coupled_and_positive_definite_over_the_workspace():
    """B depends on the level h alone (the tank's sloping walls); the hose's push (B_xq) and the supply's sag
    (B_theta,F) make it lower-triangular. Over h in [0.2, 0.8] m (the networks' box), and at 400 points of the
    whole box, the symmetric part's eigenvalues lie in [0.79, 1.26]: condition number 1.28 to 1.39."""
    gains = [model((h, 0.0, 0.0, 0.5, 0.0, 0.0))[1] for h in np.linspace(0.2, 0.8, 61)]
    conditions = [np.linalg.cond(B) for B in gains]
    assert min(conditions) == pytest.approx(1.28, abs=0.01) and max(conditions) == pytest.approx(1.39, abs=0.01)
    centre, half_width = (0.5, 0.0, 0.0, 0.5, 0.0, 0.0), (0.3, 0.4, 0.4, 0.8, 0.6, 0.6)  # the description's
    box = centre + half_width * np.random.default_rng(0).uniform(-1.0, 1.0, (400, 6))
    eigenvalues = np.array([np.linalg.eigvalsh((B + B.T) / 2) for B in gains + [model(x)[1] for x in box]])
    assert eigenvalues.min() == pytest.approx(0.79, abs=0.01) and eigenvalues.max() == pytest.approx(1.26, abs=0.01)
    assert gains[0][1, 0] == 0.2 and gains[0][2, 1] == -0.15 and np.count_nonzero(np.triu(gains[0], 1)) == 0


def test_the_description_s_reference_bounds_are_its_references_top_derivatives():
    """[plant].reference_bound is sup |h_d'|, sup |x_d''|, sup |theta_d'''| of process_rig_reference.toml."""
    reference = load_reference(loop.HERE / "process_rig_reference.toml")
    times = np.arange(0.0, STOP, 0.001)
    tops = [max(abs(c.signal.values(t)[-1]) for t in times) for c in reference.channels]
    np.testing.assert_allclose(tops, _description()["plant"]["reference_bound"], rtol=1e-3)


def _design(*options):
    done = subprocess.run([str(loop.BIN / "hypersonic-cosim"), "design", str(loop.HERE / "process_rig.toml"),
                           *options], capture_output=True, text=True, timeout=120)
    return done.returncode, done.stdout + done.stderr


def test_the_design_command_proposes_the_description_s_constants():
    """The description holds what `design --step 0.001 --algorithm jacobi` proposes (no command transform: the
    gain spans less than the theorem's factor of 2): every constant ok, the residual sets of the three relative
    degrees, and 2.07 ms Gauss-Seidel allowed."""
    code, report = _design("--step", "0.001", "--algorithm", "jacobi")
    assert code == 0, report
    assert "breaks" not in report and "warning" not in report and "command_transform" not in report
    design = _description()["design"]
    proposed = dict(line.split(" = ") for line in report.split("[design] proposed")[1].splitlines()[1:] if line)
    for key in ("b", "eps_mu", "delta_mu", "Delta", "mu_initial", "Phi"):
        assert float(proposed[key]) == design[key], key
    assert proposed["lambda"] == "[1, 2.6, 1.7]" and design["lambda"] == [1.0, 2.6, 1.7]
    assert proposed["f_nodes"] == "[1, 3, 3, 1, 3, 3]" and proposed["mu_nodes"] == "[1, 1, 1, 1, 1, 1]"
    for line in ("|e_h| <= Phi / lambda^0 = 0.013 [m]", "|e_x| <= Phi / lambda^1 = 0.005 [m]",
                 "|e_theta| <= Phi / lambda^2 = 0.004498 [rad]"):
        assert line in report
    assert "allow steps up to 2.07 ms gauss-seidel, 1.03 ms jacobi" in report


@pytest.fixture(scope="module")
def rig_system(tmp_path_factory):
    return loop.user_system(tmp_path_factory.mktemp("rig"), "Rig", ("process_rig_fmu.py", ["process_rig.py"]),
                            ("process_rig.toml", "process_rig_reference.toml"), dict(zip(OUTPUTS, (1, 2, 3))),
                            MEASURED, COMMANDS, PLANT_UNITS, STOP)


#: (step [s], order, adaptation): measured errors |e_h| [m], |e_x| [m], |e_theta| [rad] and step-to-step
#: changes of q [m3/s], F [N], V [V] after 10 s of 20
RUNS = {
    "1 ms Gauss-Seidel": (0.001, "gauss-seidel", True, (0.00156, 0.00302, 0.00295), (7.0e-5, 2.65e-4, 1.12e-3)),
    "1 ms Jacobi": (0.001, "jacobi", True, (0.00155, 0.00306, 0.00295), (7.2e-5, 2.77e-4, 1.13e-3)),
    "2 ms Gauss-Seidel (the largest the design allows)": (0.002, "gauss-seidel", True, (0.00156, 0.00302, 0.00295),
                                                           (1.40e-4, 5.36e-4, 2.25e-3)),
    "1 ms Gauss-Seidel, no adaptation": (0.001, "gauss-seidel", False, (0.0039, 0.0112, 0.0037),
                                         (2.27e-4, 1.47e-3, 2.21e-3)),
}


@pytest.mark.parametrize("case", RUNS)
def test_the_rig_runs_through_the_master(rig_system, case):
    """Inside the residual set (0.013 m, 0.005 m, 0.0045 rad) with the adaptation, in both orders and at the
    largest step; without it e_x is 2.2 times its residual set (e_h and e_theta stay inside, 2.5 and 1.2 times
    their errors with it); never on a limit. Pinned to 10 %."""
    loop.check_run(rig_system, RUNS[case], OUTPUTS, COMMANDS, JUDGED_AFTER, RESIDUAL_SET, f"{case} (m3/s, N, V)")
