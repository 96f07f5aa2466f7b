"""Where the controller holds: the paper's maneuver over a grid of flight conditions, and over host steps.

``python -m hypersonic_cosim.closed_loop.envelope [build/HypersonicLoopAllNative.ssp]`` prints the two
README tables:

* the flight-condition grid: the system through the master trimmed at each (Mach, altitude),
  only the plant's trim and the reference's V_0, h_0 moved there, the controller
  unchanged (its networks centre on the state it starts from, docs/derivation.md
  section 9);
* the host's step by ordering: the HypersonicLoop system through the master at
  each communication step, Gauss-Seidel and Jacobi.

Each case is a function of its arguments alone (no shared state), run in
worker processes.
"""
import sys
from concurrent.futures import ProcessPoolExecutor

from hypersonic_cosim.fmu_plant.errors import PlantError

from .metrics import is_clean, meets_spec, of_cosimulation
from .scenario import Scenario, at_flight_condition

MACHS = (10.0, 12.0, 15.0, 18.0)
ALTITUDES = (100_000.0, 110_000.0, 120_000.0)             #: [ft]
#: the host steps tried [s]: beyond max_step (5 ms) the controller widens its boundary layer (derivation, 7)
STEPS = (2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3, 8e-3, 1e-2)
ORDERS = ("gauss-seidel", "jacobi")
#: the master's outputs the figures need
RECORDED = ["plant.V", "plant.h", "plant.alpha", "plant.gamma", "reference.V_d", "reference.h_d",
            "controller.beta_c", "controller.delta_e", "controller.limited"]


def condition_overrides(mach, altitude):
    """The SSP parameter overrides that trim the plant at (``mach``, ``altitude`` [ft]) with the reference's V_0
    and h_0 moved there, the controller unchanged; raises PlantError where the vehicle does not trim."""
    s = at_flight_condition(Scenario(), mach, altitude)
    return {"plant.trim_mach": mach, "plant.trim_altitude": altitude, "reference.V_0": s.reference.V_0,
            "reference.h_0": s.reference.h_0}


def flight_condition(system, mach, altitude):
    """The figures of the paper's maneuver trimmed at (``mach``, ``altitude`` [ft]) through the master on
    ``system``; a string if it cannot be flown: the trim's or the master's reason."""
    try:
        overrides = condition_overrides(mach, altitude)
    except PlantError as error:  # no trim there
        return f"no trim: {error}"
    return host_step(system, 1e-3, "gauss-seidel", overrides)


def host_step(system, step, algorithm, parameters=None):
    """The figures of ``system`` through the master at ``step`` [s] in ``algorithm``'s order, with the
    ``parameters`` overrides ({"component.variable": value}); a string if the run failed: the master's reason."""
    from hypersonic_cosim.master import CoSimulationError, simulate_ssp
    try:
        results = simulate_ssp(system, step_size=step, algorithm=algorithm, parameters=parameters, outputs=RECORDED)
    except CoSimulationError as error:
        return str(error).splitlines()[0]
    return of_cosimulation(results)


def papers_law_overrides():
    """The paper's law (the default's options off) as the controller FMU's parameters."""
    from .report import PAPERS_LAW, controller_overrides
    return controller_overrides(PAPERS_LAW)


def _cells(figures):
    if isinstance(figures, str):
        return ["-", "-", "-", "-", figures]
    return [f"{figures['velocity_error']:.3f} ft/s", f"{figures['altitude_error']:.3f} ft",
            f"{figures['max_alpha_deg']:.2f} deg", f"{figures['chatter_deg']:.4f} deg",
            "yes" if meets_spec(figures) else "no"]


def grid_table(results):
    lines = ["| Mach | altitude | max abs(V - V_d), t >= 20 s | max abs(h - h_d), t >= 25 s | max abs(alpha) | "
             "chatter | meets the spec |", "|---|---|---|---|---|---|---|"]
    for (mach, altitude), figures in results:
        lines.append("| " + " | ".join([f"{mach:g}", f"{altitude:,.0f} ft", *_cells(figures)]) + " |")
    return "\n".join(lines)


def step_table(results):
    lines = ["| law | step | order | max abs(V - V_d), t >= 20 s | max abs(h - h_d), t >= 25 s | "
             "chatter: max abs(delta_e(k+1) - delta_e(k)), t >= 20 s | max abs(delta_e) | "
             "max delta_e rate the plant receives | clean |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (law, step, algorithm), f in results:
        head = f"| {law} | {step * 1e3:g} ms | {algorithm} | "
        if isinstance(f, str):
            lines.append(head + f"- | - | - | - | - | {f} |")
            continue
        clean = "yes" if is_clean(f) else "no"
        lines.append(head + f"{f['velocity_error']:.3f} ft/s | {f['altitude_error']:.3f} ft | "
                     f"{f['chatter_deg']:.4f} deg | {f['max_elevator_deg']:.2f} deg | "
                     f"{f['max_elevator_rate_deg_s']:.1f} deg/s | {clean} |")
    return "\n".join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    system = argv[0] if argv else "build/HypersonicLoopAllNative.ssp"
    conditions = [(m, a) for m in MACHS for a in ALTITUDES]
    laws = {"the default": None, "the paper's": papers_law_overrides()}
    cases = [(law, s, o) for law in laws for s in STEPS for o in ORDERS]
    with ProcessPoolExecutor() as pool:
        grid = list(zip(conditions, pool.map(flight_condition, [system] * len(conditions), *zip(*conditions))))
        steps = list(zip(cases, pool.map(host_step, [system] * len(cases), [c[1] for c in cases],
                                         [c[2] for c in cases], [laws[c[0]] for c in cases])))
    print(grid_table(grid), end="\n\n")
    print(step_table(steps))
    flown = sum(not isinstance(f, str) and meets_spec(f) for _, f in grid)
    clean = sum(not isinstance(f, str) and is_clean(f) for _, f in steps)
    print(f"\n{flown} of {len(grid)} flight conditions meet the spec; {clean} of {len(steps)} host steps are clean")
    return 0


if __name__ == "__main__":
    sys.exit(main())
