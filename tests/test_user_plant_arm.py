"""A plant nobody here had seen, the path a user takes: a two-link arm with torque units and B's condition number
75 to 91 (tests/user_plants/two_link_arm.py), its pythonfmu FMU as pythonfmu builds it (no units, no
dependencies), the design command's proposal, the exported controller and reference, and the SSP system (the
annotation pythonfmu's missing dependencies call for, the units its FMU lacks declared on the connectors) run
through the master at 1 ms in both orders and at the largest step the design allows; without the adaptation
for comparison."""
import shutil
import subprocess
import tomllib

import numpy as np
import pytest

from user_plants import loop
from user_plants.arm_designs import DESCRIPTION, paper_design, without_transform
from user_plants.two_link_arm import PAYLOAD, model, nominal

OUTPUTS, COMMANDS = ("q1", "q2"), ("tau1", "tau2")
STOP, JUDGED_AFTER = 20.0, 10.0  # s
#: what the SSD declares for the unit-less pythonfmu plant's connectors
PLANT_UNITS = {"plant": {"q1": "rad", "q1_dot": "rad/s", "q2": "rad", "q2_dot": "rad/s", "tau1": "N.m", "tau2": "N.m"}}


def _description():
    return tomllib.loads((loop.HERE / "two_link_arm.toml").read_text())


def test_the_arm_is_ill_conditioned_and_its_payload_unmodelled():
    conditions = [np.linalg.cond(model((0.0, 0.0, q2, 0.0))[1]) for q2 in np.linspace(0.3, 1.3, 41)]
    assert min(conditions) == pytest.approx(75.0, abs=0.5) and max(conditions) == pytest.approx(90.7, abs=0.5)
    assert PAYLOAD == 0.2 and not np.allclose(nominal((0, 0, 0.8, 0))[1], model((0, 0, 0.8, 0))[1])


def _design(*options):
    done = subprocess.run([str(loop.BIN / "hypersonic-cosim"), "design", str(loop.HERE / "two_link_arm.toml"),
                           *options], capture_output=True, text=True, timeout=120)
    return done.returncode, done.stdout + done.stderr


def test_the_design_command_proposes_the_description_s_constants():
    """The description holds what `design --step 0.001 --algorithm jacobi` proposes: its report has every
    constant ok and no proposal differing from it, and says the description allows 2.01 ms Gauss-Seidel."""
    code, report = _design("--step", "0.001", "--algorithm", "jacobi")
    assert code == 0, report
    assert "breaks" not in report and "warning" not in report
    design = _description()["design"]
    proposed = dict(line.split(" = ") for line in report.split("[design] proposed")[1].splitlines()[1:] if line)
    for key in ("b", "eps_mu", "delta_mu", "Delta", "mu_initial", "Phi"):
        assert float(proposed[key]) == design[key], key
    assert proposed["lambda"] == "[8.4, 8.4]" and design["lambda"] == [8.4, 8.4]
    assert "allow steps up to 2.01 ms gauss-seidel, 1.01 ms jacobi" in report


def test_from_the_nominal_model_the_design_gives_the_transform(tmp_path):
    """Without a transform no constant meets the theorem's conditions for the arm: the report says which and
    proposes B0s^(-1/2), the description's command_transform."""
    (tmp_path / "arm.toml").write_text(without_transform(DESCRIPTION.read_text()))
    (tmp_path / "two_link_arm.py").write_text((loop.HERE / "two_link_arm.py").read_text())
    done = subprocess.run([str(loop.BIN / "hypersonic-cosim"), "design", str(tmp_path / "arm.toml"), "--step",
                           "0.001", "--algorithm", "jacobi"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert "condition number 134" in done.stdout and "b > 2 (delta_mu + eps_mu) + Delta cannot hold" in done.stdout
    transform = _description()["design"]["command_transform"]
    assert f"with command_transform = {transform}" in done.stdout


@pytest.fixture(scope="module")
def arm_system(tmp_path_factory):
    return loop.user_system(tmp_path_factory.mktemp("arm"), "Arm", ("two_link_arm_fmu.py", ["two_link_arm.py"]),
                            ("two_link_arm.toml", "two_link_arm_reference.toml"), {"q1": 2, "q2": 2},
                            ("q1", "q1_dot", "q2", "q2_dot"), COMMANDS, PLANT_UNITS, STOP)


#: (step [s], order, adaptation): measured errors |e_q1|, |e_q2| [rad] and step-to-step changes of tau1, tau2
#: [N.m] after 10 s of 20
RUNS = {
    "1 ms Gauss-Seidel": (0.001, "gauss-seidel", True, (0.00048, 0.0062), (0.046, 0.0060)),
    "1 ms Jacobi": (0.001, "jacobi", True, (0.00048, 0.0062), (0.048, 0.0062)),
    "2 ms Gauss-Seidel (the largest the design allows)": (0.002, "gauss-seidel", True, (0.00048, 0.0062),
                                                           (0.094, 0.0123)),
    "1 ms Gauss-Seidel, no adaptation": (0.001, "gauss-seidel", False, (0.00103, 0.0140), (0.039, 0.0037)),
}


@pytest.mark.parametrize("case", RUNS)
def test_the_arm_flies_through_the_master(arm_system, case):
    """Inside the residual set ||T^-1|| Phi / lambda = 0.0095 rad with the adaptation, in both orders and at the
    largest step, the payload ignored by the design; without it e_q2 leaves it; never on a torque limit. Pinned
    to 10 %."""
    loop.check_run(arm_system, RUNS[case], OUTPUTS, COMMANDS, JUDGED_AFTER, 0.0095, case)


def test_b_at_the_true_bound_without_the_transform_fails(arm_system, tmp_path):
    """Item 6 of the user's report: with b set to B's true bound, as the theorem asks, and no transform, mu^a
    is driven below zero, the hysteresis sign flips and the torques ride their limits: the plant breaks the
    theorem's b > 2 (delta_mu + eps_mu) + Delta, since eps_mu cannot be below the gain's spread over the
    directions of S (6.9 against b = 0.09; docs/derivation.md, section 14)."""
    (tmp_path / "arm.toml").write_text(paper_design())
    done = subprocess.run([str(loop.BIN / "hypersonic-cosim"), "export-controller", str(tmp_path / "arm.toml"),
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    system = shutil.copytree(arm_system, tmp_path / "Arm")
    (system / "resources" / "ArmController.fmu").write_bytes((tmp_path / "ArmController.fmu").read_bytes())
    results = loop.run(system, 0.001, "gauss-seidel")
    errors, changes, limited = loop.judged(results, OUTPUTS, COMMANDS, JUDGED_AFTER)
    mu = results["controller.mu_a"]
    print(f"paper design: |e| {errors}, |du| {changes}, on a limit {limited:.1%}, mu^a in [{mu.min()}, {mu.max()}]")
    assert mu.min() == pytest.approx(-0.0743, rel=0.1) and (results["controller.sgn_h"] < 0).any()
    np.testing.assert_allclose(errors, (0.0146, 0.0370), rtol=0.1)  # outside Phi / lambda = 0.01 rad
    np.testing.assert_allclose(changes, (80.2, 100.0), rtol=0.1)   # N.m a step: chatter
    assert limited == pytest.approx(0.011, abs=0.005)
