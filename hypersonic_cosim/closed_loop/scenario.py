"""The seed's section-5 scenario: Mach 15 / 110,000 ft trim, +50 ft/s step, 100 ft sinusoid.

The numbers have one source each: the plant's configuration record
(:class:`~hypersonic_cosim.fmu_plant.configuration.PlantConfiguration`), the reference
generator's (:class:`~hypersonic_cosim.fmu_reference.commands.ReferenceParameters`) and the
controller's description (``fmu_controller/descriptions/winged_cone.toml``);
the SSP parameter sets are generated from the same records (``hypersonic_cosim.builder.parameter_sets``).
"""
from dataclasses import dataclass, field, replace

from hypersonic_cosim.fmu_controller.description import winged_cone
from hypersonic_cosim.fmu_controller.parameters import ControllerParameters
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_reference.commands import ReferenceParameters


@dataclass(frozen=True)
class Scenario:
    plant: PlantConfiguration = field(default_factory=PlantConfiguration)
    controller: ControllerParameters = field(default_factory=lambda: winged_cone().parameters())
    reference: ReferenceParameters = field(default_factory=ReferenceParameters)
    duration: float = 60.0                       #: [s]
    step: float = 1e-3                           #: communication step [s]

    @property
    def vehicle(self):
        return self.plant.vehicle


def at_flight_condition(scenario, mach, altitude):
    """``scenario`` trimmed at ``mach`` and ``altitude`` [ft], the reference's V_0 and h_0 moved there."""
    from hypersonic_cosim.fmu_plant.trim import trim
    point = trim(scenario.vehicle, mach, altitude)
    return replace(scenario, plant=replace(scenario.plant, trim_mach=mach, trim_altitude=altitude),
                   reference=replace(scenario.reference, V_0=point.state[0], h_0=altitude))
