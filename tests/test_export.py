"""Exporting a controller FMU for any plant of the paper's class (hypersonic-cosim export-controller).

A three-output description written here (r = (1, 2, 2)) exported, validated and
flown against a plant of the class written here, both as the native source FMU
(the default) and as the pythonfmu FMU (--pythonfmu); the refusals of what the
theory does not cover; the coupled-masses system of ssp/ end to end.
"""
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmi_support import Slave
from hypersonic_cosim.master import simulate_ssp

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))

THREE_OUTPUTS = """
model_name = "ThreeAxis"

[[outputs]]
name = "x"
unit = "m"
relative_degree = 1

[[outputs]]
name = "y"
unit = "m"
relative_degree = 2

[[outputs]]
name = "phi"
unit = "rad"
relative_degree = 2

[[commands]]
name = "u1"
unit = "N"
min = -100.0
max = 100.0

[[commands]]
name = "u2"
unit = "N"
min = -100.0
max = 100.0

[[commands]]
name = "u3"
unit = "N"
min = -100.0
max = 100.0

[[network_inputs]]
name = "x"
unit = "m"
centre = 0.0
half_width = 1.0
f_nodes = 3

[[network_inputs]]
name = "y"
unit = "m"
centre = 0.0
half_width = 1.0
f_nodes = 3

[[network_inputs]]
name = "y_dot"
unit = "m/s"
centre = 0.0
half_width = 2.0

[[network_inputs]]
name = "phi"
unit = "rad"
centre = 0.0
half_width = 1.0

[[network_inputs]]
name = "phi_dot"
unit = "rad/s"
centre = 0.0
half_width = 2.0

[design]
lambda = [1.0, 2.0, 2.0]
k_f = [20.0, 20.0, 20.0]
k_pd = 2.0
sigma_v = 0.2
sigma_f = 0.2
sigma_mu = 2.0
delta_mu = 0.05
Delta = 0.05
b = 0.5
eps_mu = 0.05
Phi = 0.05
k_mu = 0.5
mu_initial = 1.0
f_width = 0.5
mu_width = 0.5
hysteresis_initial = 1
"""

#: the test's plant: x' = f1 + (B u)_1, y'' = f2 + (B u)_2, phi'' = f3 + (B u)_3, (B + B^T)/2 eigenvalues >= 0.9
B_PLANT = np.array([[1.0, 0.2, 0.0], [0.2, 1.5, 0.1], [0.0, 0.1, 2.0]]) + np.array([[0, 0.3, 0], [-0.3, 0, 0],
                                                                                       [0, 0, 0]])


def _drift(s):
    x, y, y_dot, phi, phi_dot = s
    return np.array([-x + 0.5 * math.sin(y), -2.0 * y - 0.5 * y_dot + 0.3 * phi**2,
                     -phi - 0.3 * phi_dot + 0.2 * math.sin(x)])


def _rates(s, u):
    a = _drift(s) + B_PLANT @ u
    return np.array([a[0], s[2], a[1], s[4], a[2]])


def _references(t):
    """(x_d, x_d'), (y_d, y_d', y_d''), (phi_d, phi_d', phi_d'')."""
    return {"x_d": 0.3 * math.sin(0.5 * t), "x_d_dot": 0.15 * math.cos(0.5 * t),
            "y_d": 0.2 * math.sin(0.7 * t), "y_d_dot": 0.14 * math.cos(0.7 * t),
            "y_d_ddot": -0.098 * math.sin(0.7 * t), "phi_d": 0.1, "phi_d_dot": 0.0, "phi_d_ddot": 0.0}


def _export(description, tmp_path, *options):
    path = tmp_path / "description.toml"
    path.write_text(description)
    return subprocess.run([COMMAND, "export-controller", str(path), "--out", str(tmp_path), *options],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module", params=["native", "pythonfmu"])
def three_axis(request, tmp_path_factory):
    """The export of THREE_OUTPUTS: the native source FMU (the default) and the pythonfmu FMU (--pythonfmu)."""
    folder = tmp_path_factory.mktemp(f"three_axis_{request.param}")
    done = _export(THREE_OUTPUTS, folder, *(["--pythonfmu"] if request.param == "pythonfmu" else []))
    assert done.returncode == 0, done.stderr
    fmu = folder / "ThreeAxis.fmu"
    assert done.stdout == f"{fmu} (fmpy validate: no problems)\n"
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    # both carry binaries for linux64 and win64 (pythonfmu's load CPython); only the native FMU has sources and
    # only the pythonfmu FMU Python modules
    assert {"binaries/linux64/ThreeAxis.so", "binaries/win64/ThreeAxis.dll"} <= set(names)
    assert ("sources/buildDescription.xml" in names) == (request.param == "native")
    assert any(name.endswith(".py") for name in names) == (request.param == "pythonfmu")
    return fmu


def test_the_export_is_valid_and_its_interface_follows_the_description(three_axis):
    assert validate_fmu(str(three_axis)) == []
    md = read_model_description(str(three_axis))
    inputs = {v.name: v.unit for v in md.modelVariables if v.causality == "input"}
    assert inputs == {"x_d": "m", "x_d_dot": "m/s", "y_d": "m", "y_d_dot": "m/s", "y_d_ddot": "m/s2",
                      "phi_d": "rad", "phi_d_dot": "rad/s", "phi_d_ddot": "rad/s2",
                      "x": "m", "y": "m", "y_dot": "m/s", "phi": "rad", "phi_dot": "rad/s"}
    units = {v.name: v.unit for v in md.modelVariables}
    # S_i in units of y_i^(r_i - 1): x (r = 1) m, y m/s, phi rad/s; mixed units: S_norm is a plain number
    assert (units["S_x"], units["S_y"], units["S_phi"], units["S_norm"]) == ("m", "m/s", "rad/s", "1")
    assert (units["u1"], units["k_f_y"], units["lambda_phi"]) == ("N", "1/s2", "1/s")
    commands = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert commands["u1"] == set(inputs)  # every input reaches the commands within a step


def test_the_export_tracks_a_plant_of_the_class(three_axis):
    """The exported FMU, stepped by fmpy, against the plant above: errors inside the residual set
    |e_i| <= Phi / lambda_i^(r_i - 1) after 20 s."""
    dt, steps = 1e-3, 25_000
    state = np.array([0.2, -0.1, 0.0, 0.3, 0.0])  # off the references at t = 0
    names = ["u1", "u2", "u3"]
    late = np.zeros(3)
    with Slave(three_axis) as fmu:
        for k in range(steps):
            t = k * dt
            measured = dict(zip(("x", "y", "y_dot", "phi", "phi_dot"), state))
            fmu.set({**_references(t), **measured})
            if k == 0:
                fmu.initialize()
            u = np.array(fmu.get(names))
            if t >= 20.0:
                errors = [state[0] - _references(t)["x_d"], state[1] - _references(t)["y_d"],
                          state[3] - _references(t)["phi_d"]]
                late = np.maximum(late, np.abs(errors))
            fmu.fmu.doStep(t, dt)
            k1 = _rates(state, u)
            k2 = _rates(state + 0.5 * dt * k1, u)
            k3 = _rates(state + 0.5 * dt * k2, u)
            k4 = _rates(state + dt * k3, u)
            state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    bound = 0.05 / np.array([1.0, 2.0, 2.0]) ** np.array([0, 1, 1])
    print(f"late errors {late}, residual set {bound}")
    assert np.all(late < bound)


@pytest.mark.parametrize("change, message", [
    (("relative_degree = 1", "relative_degree = 0"), "outputs[1].relative_degree: 0 must be an integer >= 1"),
    (('[[commands]]\nname = "u3"\nunit = "N"\nmin = -100.0\nmax = 100.0\n', ""),
     "commands: 2 commands for 3 outputs: the method needs as many commands as outputs"),
    (("b = 0.5", "b = 0.2"), "[design]: b = 0.2 must exceed 2 (delta_mu + eps_mu) + Delta = 0.25"),
    (("Phi = 0.05", "Phi = 0.05\ngain = 3.0"), "design.gain: unknown key"),
    (('unit = "rad"\nrelative_degree', 'unit = ""\nrelative_degree'), "outputs[3].unit: '' must be a non-empty"),
    (('unit = "rad"\nrelative_degree', 'unit = "furlong"\nrelative_degree'),
     "outputs[3].unit: 'furlong' is not a unit the build knows"),
    (('name = "y_dot"\nunit = "m/s"\n', 'name = "y_dot"\nunit = "m/s"\ncentre_on_reference = true\n'),
     "network_inputs[3].centre_on_reference: 'y_dot' is no output: only an output's network input has a reference"),
])
@pytest.mark.parametrize("options", [(), ("--pythonfmu",)])
def test_what_the_theory_does_not_cover_is_refused_with_its_reason(tmp_path, change, message, options):
    old, new = change
    assert THREE_OUTPUTS.count(old) >= 1
    done = _export(THREE_OUTPUTS.replace(old, new, 1), tmp_path, *options)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hypersonic-cosim: refused: ") and message in lines[0], lines
    assert not list(tmp_path.glob("*.fmu"))


@pytest.fixture(scope="module")
def masses_system(built_fmus):
    return next(iter(built_fmus.values())).with_name("CoupledMasses.ssp")


def _late_errors(data):
    late = data["time"] >= 25.0
    return np.abs(data["controller.e_q1"][late]).max(), np.abs(data["controller.e_q2"][late]).max()


def test_the_coupled_masses_converge_into_their_residual_set(masses_system):
    """Phi / lambda = 0.025 m; measured 0.0196 and 0.0223 m after 25 s, starting 0.3 and 0.2 m off."""
    data = simulate_ssp(masses_system, outputs=["controller.e_q1", "controller.e_q2", "controller.u1"])
    errors = _late_errors(data)
    print(f"coupled masses, |e| after 25 s: {errors}")
    assert errors == pytest.approx((0.01956, 0.02226), rel=0.05) and max(errors) < 0.025
    assert abs(data["controller.e_q1"][0]) == pytest.approx(0.3)


def test_without_adaptation_the_coupled_masses_do_not(masses_system):
    frozen = {"controller.k_f_q1": 1e-12, "controller.k_f_q2": 1e-12, "controller.k_mu": 1e-12}
    data = simulate_ssp(masses_system, parameters=frozen, outputs=["controller.e_q1", "controller.e_q2"])
    errors = _late_errors(data)
    print(f"without adaptation: {errors}")
    assert max(errors) > 0.025
