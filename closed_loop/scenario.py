"""The seed's section-5 scenario: Mach 15 / 110,000 ft trim, +50 ft/s step, 100 ft sinusoid.

One definition of the numbers; the SSP parameter set is checked against it.
"""
import math
from dataclasses import dataclass, field

from fmu_controller.parameters import ControllerParameters
from fmu_plant.vehicle import VehicleParameters


@dataclass(frozen=True)
class Scenario:
    vehicle: VehicleParameters = field(default_factory=VehicleParameters)
    controller: ControllerParameters = field(default_factory=ControllerParameters)
    trim_mach: float = 15.0                      #: [-]
    trim_altitude: float = 110_000.0             #: h_0 [ft]
    velocity_step: float = 50.0                  #: [ft/s]
    velocity_step_time: float = 0.0              #: [s]
    prefilter_bandwidth: float = 1.0             #: omega of the 4th-order step prefilter [rad/s]
    prefilter_order: int = 4                     #: > relative degree of V (3): V_d''' continuous
    altitude_amplitude: float = 100.0            #: [ft]
    altitude_frequency: float = 0.1 * math.pi    #: [rad/s]
    duration: float = 60.0                       #: [s]
    step: float = 1e-3                           #: communication step [s]
