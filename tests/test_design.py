"""The design procedure (hypersonic-cosim design): its step rule against simulated sampled loops, the theorem's
conditions on an ill-conditioned plant, the proposal of a command transform, and the command's report."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.design.knowledge import KnowledgeError, plant_knowledge, stated
from hypersonic_cosim.design.procedure import design, largest_stable_gain, propose_transform, step_gain
from hypersonic_cosim.fmu_controller.description import parse_description
from user_plants.arm_designs import paper_design, set_keys

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
PLANTS = Path(__file__).resolve().parent / "user_plants"


def _grows(A, q, delay, steps=4000):
    """Whether S_{k+1} = S_k - q A S_{k-delay} grows from a generic start: the sampled loop in the layer."""
    rng = np.random.default_rng(0)
    history = [rng.normal(size=len(A)) for _ in range(delay + 1)]
    for _ in range(steps):
        history.append(history[-1] - q * A @ history[-1 - delay])
        history.pop(0)
    return np.linalg.norm(history[-1]) > 1.0


@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("A", [np.diag([0.5, 2.0]), np.array([[1.0, 0.8], [-0.8, 1.0]]),
                               np.array([[1.0, 3.0], [-3.0, 0.4]])], ids=["symmetric", "skew", "strongly skew"])
def test_the_step_rule_is_the_stability_limit_of_the_sampled_loop(A, delay):
    q = float(np.min(largest_stable_gain(np.linalg.eigvals(A), delay)))
    assert not _grows(A, 0.97 * q, delay)
    assert _grows(A, 1.03 * q, delay)


def test_the_step_rule_matches_the_closed_forms():
    assert largest_stable_gain([2.0 + 0j], 0)[0] == pytest.approx(1.0)       # |1 - q lambda| < 1: q < 2 / lambda
    assert largest_stable_gain([2.0 + 0j], 1)[0] == pytest.approx(0.5, rel=1e-12)  # z^2 - z + c: c < 1


#: the arm's description with the constants of a first reading of the theorem and its nominal model
DESCRIPTION = paper_design()


def _description(text=DESCRIPTION):
    import tomllib
    return parse_description(tomllib.loads(text), "arm.toml")


@pytest.fixture(scope="module")
def arm_knowledge():
    description = _description()
    return plant_knowledge({"function": "two_link_arm:nominal"}, description, PLANTS)


def test_the_arm_is_outside_the_theorem_without_a_transform(arm_knowledge):
    """B = M^-1 spans a factor of 134: the gain along S ranges over [0.10, 14] at one x, so no mu^a(x) is within
    eps_mu < b / 2 of it, and b > 2 (delta_mu + eps_mu) + Delta fails: the condition the plant violates."""
    k = arm_knowledge
    assert k.sym_eig_min == pytest.approx(0.1045, rel=0.01) and k.sym_eig_max == pytest.approx(13.96, rel=0.01)
    assert k.spread == pytest.approx(6.93, rel=0.01) and k.condition == pytest.approx(134, rel=0.01)
    result = design(_description(), k, 1e-3, "gauss-seidel", (0.7, 0.2))
    assert result.breaks and not result.proposal
    assert [f.key for f in result.findings] == ["eps_mu"]
    assert "b > 2 (delta_mu + eps_mu) + Delta cannot hold" in result.findings[0].reason


def test_the_proposed_transform_brings_the_gain_near_the_identity(arm_knowledge):
    T = propose_transform(arm_knowledge.nominal_gain)
    transformed = _description(DESCRIPTION.replace("[plant]", f"command_transform = {T}\n[plant]"))
    k = plant_knowledge({"function": "two_link_arm:nominal"}, transformed, PLANTS)
    assert k.condition == pytest.approx(1.29, rel=0.02) and k.spread == pytest.approx(0.125, rel=0.02)
    for order, Phi in (("gauss-seidel", 0.0079), ("jacobi", 0.016)):
        result = design(transformed, k, 1e-3, order, (0.7, 0.2), (0.01, 0.01))
        proposal = result.proposal
        assert proposal["b"] == pytest.approx(0.77) and proposal["eps_mu"] == pytest.approx(0.14)
        assert proposal["b"] > 2 * (proposal["delta_mu"] + proposal["eps_mu"]) + proposal["Delta"]
        assert proposal["Phi"] == pytest.approx(Phi)
        # the description's own b = 0.09 breaks the step rule at 1 ms: 0.73 ms Gauss-Seidel, half that Jacobi
        assert result.largest_step["jacobi"] == pytest.approx(result.largest_step["gauss-seidel"] / 2, rel=0.05)
        assert result.largest_step["gauss-seidel"] == pytest.approx(7.3e-4, rel=0.02)


def test_stated_bounds_stand_for_every_gain_they_allow():
    k = stated({"sym_eig_min": 0.5, "sym_eig_max": 2.0, "drift_bound": [1.0, 1.0]}, 2, None)
    assert k.spread == 0.75 and k.sigma_max == 2.0
    # every lambda with Re >= 0.5 and |lambda| <= 2 is allowed: the Gauss-Seidel limit 2 Re lambda / |lambda|^2
    # is lowest at Re = 0.5, |lambda| = 2: 0.25; a symmetric gain would allow 2 / 2 = 1
    assert step_gain(k, "gauss-seidel") == pytest.approx(0.25, rel=1e-3)
    assert step_gain(k, "jacobi") < step_gain(k, "gauss-seidel")


@pytest.mark.parametrize("table, message", [
    ({}, "give function = 'module:function' (sampled), or the bounds sym_eig_min, sym_eig_max, drift_bound"),
    ({"function": "two_link_arm"}, "must be 'module:function'"),
    ({"function": "no_such_module:f"}, "module 'no_such_module' cannot be imported"),
    ({"function": "two_link_arm:nothing"}, "module 'two_link_arm' has no 'nothing'"),
    ({"function": "two_link_arm:mass_matrix"}, "two_link_arm:mass_matrix at x = "),
    ({"sym_eig_min": 1.0, "sym_eig_max": 0.5, "drift_bound": [1, 1]}, "sym_eig_max: 0.5 is below sym_eig_min"),
    ({"sym_eig_min": 0.5, "sym_eig_max": 1.0, "drift_bound": [1]}, "drift_bound: must be a list of 2 numbers"),
])
def test_what_the_design_cannot_use_is_refused_naming_the_key(table, message):
    with pytest.raises(KnowledgeError, match="^.*" + message.replace("(", r"\(").replace(")", r"\)")):
        plant_knowledge(table, _description(), PLANTS)


def _write(tmp_path, text):
    path = tmp_path / "arm.toml"
    path.write_text(text)
    (tmp_path / "two_link_arm.py").write_text((PLANTS / "two_link_arm.py").read_text())
    return path


def test_the_command_reports_the_violated_condition_and_proposes(tmp_path):
    done = subprocess.run([COMMAND, "design", str(_write(tmp_path, DESCRIPTION)), "--step", "0.001", "--algorithm",
                           "jacobi"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    out = done.stdout
    assert out.startswith("ArmController (arm.toml) for a 1 ms jacobi host\n")
    assert "condition number 134" in out and "b > 2 (delta_mu + eps_mu) + Delta cannot hold" in out
    assert "with command_transform = [[3.07, 0.07669], [0.07669, 0.2768]]" in out
    assert "\n[design] proposed" in out and "\nPhi = 0.016\n" in out


def test_the_command_passes_a_description_that_meets_every_condition(tmp_path):
    text = set_keys(DESCRIPTION.replace("[plant]", "command_transform = [[3.07, 0.07669], [0.07669, 0.2768]]\n[plant]"),
                    b="0.77", eps_mu="0.14", delta_mu="0.12", Delta="0.12", Phi="0.02", **{"lambda": "[6.0, 6.0]"})
    done = subprocess.run([COMMAND, "design", str(_write(tmp_path, text)), "--step", "0.001"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "breaks" not in done.stdout


def test_the_command_refuses_a_description_without_plant_knowledge(tmp_path):
    path = _write(tmp_path, DESCRIPTION.split("[plant]")[0])
    done = subprocess.run([COMMAND, "design", str(path), "--step", "0.001"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert done.stderr.startswith("hypersonic-cosim: refused: ") and "no [plant] table" in done.stderr
