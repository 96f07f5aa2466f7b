"""The direct-loop runs the scenario tests share, each a function of its name alone (run in worker processes)."""
from dataclasses import replace

from hypersonic_cosim.closed_loop.direct import run
from hypersonic_cosim.closed_loop.report import (
    NAVIGATION_MEASUREMENT,
    OUTPUT_FEEDBACK,
    PAPERS_LAW,
    altitude_noise,
    with_controller,
    with_noise,
    with_papers_law,
)
from hypersonic_cosim.closed_loop.scenario import Scenario, at_flight_condition
from hypersonic_cosim.fmu_plant.sensors import NAVIGATION_GRADE
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

#: a vehicle off the nominal model in every factor the plant has, the controller unchanged
PERTURBED_VEHICLE = VehicleParameters(mass=1.05 * 9375.0, density_factor=1.1, lift_factor=0.9, drag_factor=1.1,
                                      moment_factor=1.1, thrust_factor=0.9)


def _perturbed():
    scenario = Scenario()
    return replace(scenario, plant=replace(scenario.plant, vehicle=PERTURBED_VEHICLE))


#: (co-simulation signal, the direct loop's column of the same quantity): what the to-the-bit comparisons compare
PAIRS = (("plant.V", "V"), ("plant.gamma", "gamma"), ("plant.h", "h"), ("plant.alpha", "alpha"), ("plant.q", "q"),
         ("plant.beta", "beta"), ("plant.beta_dot", "beta_dot"), ("reference.V_d", "V_d"), ("reference.h_d", "h_d"),
         ("controller.beta_c", "beta_c"), ("controller.delta_e", "delta_e"), ("controller.mu_a", "mu_a"),
         ("controller.f_a_V", "f_a_V"), ("controller.f_a_h", "f_a_h"), ("controller.S_norm", "S_norm"))

#: name: (scenario, mode of hypersonic_cosim.closed_loop.direct.run)
CASES = {
    "adaptive": (Scenario, "adaptive"),
    "known": (Scenario, "known"),
    "frozen": (Scenario, "frozen"),
    "papers_law": (with_papers_law, "adaptive"),
    "perturbed": (_perturbed, "adaptive"),
    "mach12_100kft": (lambda: at_flight_condition(Scenario(), 12.0, 100_000.0), "adaptive"),
    "output_feedback": (lambda: with_controller(OUTPUT_FEEDBACK), "adaptive"),
    "output_feedback_paper_law": (lambda: with_controller({**PAPERS_LAW, "measurement": 1, "Phi": 20.0}), "adaptive"),
    "noisy": (with_noise, "adaptive"),
    "noisy_output_feedback": (lambda: with_noise(with_controller(OUTPUT_FEEDBACK)), "adaptive"),
    # the instability: the boundary layer as designed, 1e-8 ft on h; and with the layer kept below the bandwidth
    "output_feedback_fixed_layer_1e-8_ft": (
        lambda: with_noise(with_controller({**OUTPUT_FEEDBACK, "layer_gain": 0.0}), altitude_noise(1e-8)), "adaptive"),
    "output_feedback_1e-8_ft": (lambda: with_noise(with_controller(OUTPUT_FEEDBACK), altitude_noise(1e-8)),
                                "adaptive"),
    "output_feedback_1e-5_ft": (lambda: with_noise(with_controller(OUTPUT_FEEDBACK), altitude_noise(1e-5)),
                                "adaptive"),
    "navigation_grade": (lambda: with_noise(sensors=NAVIGATION_GRADE), "adaptive"),
    "navigation_measured": (lambda: with_noise(with_controller(NAVIGATION_MEASUREMENT), NAVIGATION_GRADE), "adaptive"),
}


def run_case(name):
    scenario, mode = CASES[name]
    return run(scenario(), mode)
