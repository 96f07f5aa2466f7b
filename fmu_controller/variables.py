"""The controller FMU's variable table, derived from a controller description.

:func:`controller_table` turns a :class:`~fmu_controller.description.ControllerDescription`
into the FMU's interface: the references and measurements each output needs,
the signals the networks take, the commands and diagnostics, and one
parameter per design constant, each with its unit derived from the loop's
units: S_i in units of y_i^(r_i - 1), f_i and v_i of y_i^(r_i), mu (S^T B S =
mu ||S||^2, B taking u_i to y_i^(r_i)) of y_i^(r_i) per u_i, u_bar (u = u_bar
S_1) of the commands (with a command transform the law works on T^T S and u = T w:
all of its quantities plain numbers, T_ji in units of u_j); a scalar over channels whose units differ (by
dimension and factor, however spelt) is a plain number, "1".
The adapter registers its variables from the table and maps each parameter
to its field of :class:`~fmu_controller.parameters.ControllerParameters`; the
build step writes units, ranges, start values and the model structure from it.
"""
from typing import NamedTuple

from .description import PER_OUTPUT
from .fmi.table import Variable
from .fmi.units import product, same

#: the ordinal of each derivative of a reference, up to description.MAX_RELATIVE_DEGREE
_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth")


def derivative_name(name, k):
    """``name`` with k dots: V, V_dot, V_ddot, V_dddot, ..."""
    return name if k == 0 else f"{name}_{'d' * k}ot"


def per_second(unit, k):
    """The unit of the k-th time derivative of a quantity in ``unit``: 'ft/s' 3 times is 'ft/s4' (0 times
    ``unit`` as the description spells it)."""
    return product((unit, 1), ("s", -k)) if k else unit


def _common(units, declared, what):
    """(the one unit all channels share, the first's name, and ""), or ("1" and a note saying why not)."""
    if all(same(unit, units[0], declared) for unit in units):
        return units[0], ""
    return "1", f" (numeric: the {what}' units differ)"


class Layout(NamedTuple):
    """Where the core's grouped inputs sit among the FMU's inputs, and what each output is."""

    measured: tuple        #: per output, the input names y_i .. y_i^(r_i - 1)
    references: tuple      #: per output, the input names y_d,i .. y_d,i^(r_i)
    network: tuple         #: the network inputs' names, in order
    positions: tuple       #: per command, the input with the actuator's position, or "" for none
    table: tuple           #: the whole variable table


def controller_table(description):
    """The :class:`Layout` (with the variable table) of the controller FMU for ``description``."""
    outputs, commands, network = description.outputs, description.commands, description.network_inputs
    design = description.design
    measured = tuple(tuple(derivative_name(o.name, k) for k in range(o.relative_degree)) for o in outputs)
    references = tuple(tuple(derivative_name(f"{o.name}_d", k) for k in range(o.relative_degree + 1))
                       for o in outputs)
    declared = description.units
    surface_units = [per_second(o.unit, o.relative_degree - 1) for o in outputs]
    drift_units = [per_second(o.unit, o.relative_degree) for o in outputs]
    transformed = "command_transform" in design
    m = len(outputs)
    # with a command transform the law works on T^T S and u = T w (docs/derivation.md, section 13): T^T mixes
    # the channels' units, so its surfaces, known terms, drift estimates, gain and w are plain numbers
    law_surface_units = ["1"] * m if transformed else surface_units
    law_drift_units = ["1"] * m if transformed else drift_units
    law_units = ["1"] * m if transformed else [c.unit for c in commands]
    # B takes u_i to y_i^(r_i), so mu (S^T B S = mu ||S||^2) is in units of y_i^(r_i) per u_i
    gain_units = [product((unit, 1), (w, -1)) for unit, w in zip(law_drift_units, law_units)]
    s_unit, mixed = _common(law_surface_units, declared, "surfaces")
    mu_unit, mu_note = _common(gain_units, declared, "channels")
    u_unit, u_note = _common(law_units, declared, "commands")
    if transformed:
        mixed = mu_note = u_note = " (numeric: the command transform mixes the channels, T^T S)"
    # theta_mu' = k_mu ||S|| u_bar g_mu (4.7), theta_mu in units of mu: k_mu = mu / (S s u_bar)
    k_mu_unit, k_mu_note = ((product((mu_unit, 1), (s_unit, -1), ("s", -1), (u_unit, -1)), "")
                            if not (mixed or mu_note or u_note) else ("1", " (numeric: the channels' units differ)"))

    # input start values: a steady state at the networks' centre, each reference equal to its measurement
    centres = {n.name: n.centre for n in network}
    inputs = []
    for o, names in zip(outputs, references):
        for k, name in enumerate(names):
            what = f"Commanded {o.description} {o.name}_d" if k == 0 else f"{_ORDINALS[k - 1].capitalize()} " \
                                                                          f"derivative of {o.name}_d"
            start = centres.get(o.name, 0.0) if k == 0 else 0.0
            inputs.append(Variable(name, "input", per_second(o.unit, k), what, start))
    measured_names = {n for names in measured for n in names}
    for o, names in zip(outputs, measured):
        for k, name in enumerate(names):
            what = f"Measured {o.description} {o.name}" if k == 0 else f"Measured {_ORDINALS[k - 1]} " \
                f"derivative of {o.name} (ignored with measurement = 1: estimated from {o.name}; the highest also " \
                f"with measurement = 2, estimated from the one below)"
            inputs.append(Variable(name, "input", per_second(o.unit, k), what, centres.get(name, 0.0)))
    for k, n in enumerate(network):
        if n.name not in measured_names:
            inputs.append(Variable(n.name, "input", n.unit, f"{n.description.capitalize()} (network input "
                                                            f"{k + 1})", n.centre))
    for c in commands:
        if c.position:
            inputs.append(Variable(c.position, "input", c.unit, f"Present position of the {c.description} actuator "
                                   f"(the first command's rate limit counts from it)", 0.0))
    all_inputs = tuple(v.name for v in inputs)
    network_names = tuple(n.name for n in network)

    law = "T u_bar S_1" if transformed else "u_bar S_1"
    results = [Variable(c.name, "output", c.unit, f"Command {j + 1}: {c.description}, u = {law} (4.4)",
                        depends_on=all_inputs) for j, c in enumerate(commands)]
    for o, names, refs in zip(outputs, measured, references):
        results.append(Variable(f"e_{o.name}", "output", o.unit, f"Tracking error {o.name} - {o.name}_d",
                                depends_on=(refs[0], names[0])))
    every_surface_input = tuple(n for names, refs in zip(measured, references) for n in names + refs[:-1])
    every_known_input = tuple(n for names, refs in zip(measured, references) for n in names[1:] + refs[1:])
    mix = ", mixed by T^T (the law's channel)" if transformed else ""
    for o, names, refs, unit in zip(outputs, measured, references, law_surface_units):
        results.append(Variable(f"S_{o.name}", "output", unit,
                                f"Sliding surface of {o.name}: (d/dt + lambda_{o.name})^{o.relative_degree - 1} "
                                f"e_{o.name}{mix}",
                                depends_on=every_surface_input if transformed else names + refs[:-1]))
    results.append(Variable("S_norm", "output", s_unit, "||S||" + mixed, min=0.0, depends_on=every_surface_input))
    for o, names, refs, unit in zip(outputs, measured, references, law_drift_units):
        results.append(Variable(f"v_{o.name}", "output", unit, f"Known term v of the {o.name} channel{mix}",
                                depends_on=every_known_input if transformed else names[1:] + refs[1:]))
    for o, unit in zip(outputs, law_drift_units):
        results.append(Variable(f"f_a_{o.name}", "output", unit, f"Network estimate f^a of the {o.name} channel's "
                                                                 f"drift", depends_on=network_names))
    results += [
        Variable("mu_a", "output", mu_unit, "Network estimate mu^a of the gain function mu" + mu_note,
                 depends_on=network_names),
        Variable("mu_c", "output", mu_unit, "mu^a + delta_mu sgn_h(mu^a), the divisor of the law" + mu_note,
                 depends_on=network_names),
        Variable("sgn_h", "output", "1", "Hysteresis sign of mu^a (4.2), +1 or -1", min=-1.0, max=1.0,
                 variability="discrete", depends_on=network_names),
        Variable("rho", "output", "1", "Switch of the special sigma-modification (4.8)", min=0.0, max=1.0,
                 depends_on=network_names),
        Variable("u_bar", "output", u_unit, "Total control effort u_bar (4.5), in units of the "
                 + ("law's channels w (u = T w)" if transformed else "commands") + u_note,
                 depends_on=all_inputs),
        Variable("limited", "output", "1", "1 where an actuator limit changed the law's command (the weights then "
                 "stay: anti-windup), else 0", min=0.0, max=1.0, variability="discrete", depends_on=all_inputs),
    ]

    def parameter(name, unit, description_, start, core, minimum=0.0, maximum=None, kind="Real"):
        return Variable(name, "parameter", unit, description_, start, minimum, maximum, kind, core=core)

    parameters = []
    extra = design["differentiator_extra_order"]
    for key, field in PER_OUTPUT.items():
        for i, o in enumerate(outputs):
            unit, text = {"lambda": ("1/s", f"Bandwidth lambda of the {o.name} sliding surface (> 0)"),
                          "k_f": ("1/s2", f"Adaptation gain of f^a of the {o.name} channel (> 0)"),
                          "k_I": ("1/s", f"Gain of the optional integral term of the {o.name} surface, sigma = S + "
                                         f"k_I int S dt (0: the paper's law)"),
                          "k_lin": ("1/s", f"Gain of the optional linear feedback on the {o.name} surface, "
                                           f"{o.name}'s command - k_lin S / b inside the boundary layer "
                                           f"as outside it (0: the paper's law)"),
                          "k_layer": ("1", f"Gain of the optional in-layer feedback on the {o.name} surface, as a "
                                           f"multiple of k_PD: {o.name}'s command - k_layer k_PD (1 - ||S|| / Phi) "
                                           f"S~ / mu^c inside the boundary layer, S~ the surface low-passed over "
                                           f"layer_filter; 0 outside it (0: the paper's law)"),
                          "L": (per_second(o.unit, o.relative_degree + extra), f"Lipschitz constant L >= sup "
                                f"|{o.name}^({o.relative_degree + extra})| of the {o.name} differentiator (order "
                                f"{o.relative_degree - 1 + extra} on {o.name} with measurement = 1, "
                                f"{o.relative_degree - max(1, o.relative_degree - 1) + extra} on its highest measured "
                                f"derivative with measurement = 2; > 0 there)"),
                          "filter_crossover": ("1/s", f"Crossover kappa of the complementary filters on the measured "
                                               f"{o.name} and its supplied derivatives below the highest, each "
                                               f"carried by the next ones (measurement = 0 or 2; 0: as measured, "
                                               f"the paper's law)"),
                          "sensor_lead": ("s", f"Lead tau the measured {o.name} and its derivatives are taken "
                                          f"with, y^(k) + tau y^(k+1) where y^(k+1) is measured too, before "
                                          f"the filters: "
                                          f"a sensor's lag plus half its sample period (0: as measured, the "
                                          f"paper's law)"),
                          "blend_rate": ("1/s", f"Rate a of the blend p, (d/dt + a)^{o.relative_degree} p = 0 "
                                         f"through the first step's {o.name} errors: the {o.name} surface on e - p "
                                         f"starts at zero (0: the paper's surface)")}[key]
            parameters.append(parameter(f"{key}_{o.name}", unit, text, float(design[key][i]), (field, i)))
    scalar_rows = (
        ("k_pd", "1/s", "PD gain k_PD (> 0)"),
        ("sigma_v", "1", "Time-varying sliding gain on ||v||"),
        ("sigma_f", "1", "Time-varying sliding gain on ||f^a||"),
        ("sigma_mu", "1", "Gain of the special sigma-modification"),
        ("delta_mu", mu_unit, "Hysteresis width of the switching law" + mu_note),
        ("Delta", mu_unit, "Width of rho's linear ramp (> 0)" + mu_note),
        ("b", mu_unit, "Lower bound of mu, Assumption 1 (> 2 (delta_mu + eps_mu) + Delta)" + mu_note),
        ("eps_mu", mu_unit, "Designer's bound on mu's approximation error (SAER = (delta_mu + eps_mu)/b < 1/2)"
         + mu_note),
        ("Phi", s_unit, "Boundary layer and dead zone of ||S|| (> 0)" + mixed),
        ("layer_gain", per_second(s_unit, 1), "Gain-bandwidth G of the boundary layer with measurement >= 1: Phi "
         "is kept at least G / omega_i, omega_i = (L_i / e_i)^(1/(n_i + 1)) the bandwidth of each differentiator at "
         "its mean innovation e_i (0: Phi as designed)" + mixed),
        ("layer_filter", "s", "Time constant of the first-order low-pass the in-layer feedback (k_layer) takes the "
         "surfaces through (0: unfiltered)"),
        ("k_mu", k_mu_unit, "Adaptation gain of mu^a (> 0)" + k_mu_note),
        ("mu_initial", mu_unit, "Initial estimate of mu: the fixed offset of mu^a" + mu_note),
        ("f_width", "1", "Width sigma of the f networks' Gaussians, on the normalised input (> 0)"),
        ("mu_width", "1", "Width sigma of the mu network's Gaussians, on the normalised input (> 0)"),
    )
    for name, unit, text in scalar_rows:
        parameters.append(parameter(name, unit, text, float(design[name]), (name, None),
                                    None if name == "mu_initial" else 0.0))
    guard = description.protection
    if guard is not None:  # the protected input and output are fixed at export: they set these units
        unit_in = next(n.unit for n in network if n.name == guard.input)
        surface = surface_units[[o.name for o in outputs].index(guard.output)]
        parameters.append(parameter("protection_limit", unit_in, f"Where the protection of {guard.input} starts: "
                                    f"|{guard.input}| beyond it enters the {guard.output} surface (> 0)", guard.limit,
                                    ("protection_limit", None)))
        parameters.append(parameter("protection_gain", product((surface, 1), (unit_in, -1)), f"Gain of the "
                                    f"protection of {guard.input} in the {guard.output} surface, S + gain "
                                    f"dz({guard.input}) (0: none)", guard.gain, ("protection_gain", None)))
        parameters.append(parameter("protection_lead", "s", f"Lead of the protection of {guard.input}: dz of "
                                    f"{guard.input} + lead d{guard.input}/dt, the rate by the backward difference "
                                    f"over the last step, so that it acts before the limit (0: dz({guard.input}))",
                                    guard.lead, ("protection_lead", None), 0.0))
    for prefix, field, what in (("f_nodes", "f_nodes", "Grid points of the f networks along"),
                                ("mu_nodes", "mu_nodes", "Grid points of the mu network along")):
        for k, n in enumerate(network):
            parameters.append(parameter(f"{prefix}[{k + 1}]", "1", f"{what} {n.name}", getattr(n, field), (field, k),
                                        1, None, "Integer"))
    for k, n in enumerate(network):
        parameters.append(parameter(f"net_centre[{k + 1}]", n.unit, f"Centre of the normalisation of network "
                                    f"input {n.name}", n.centre, ("network_centre", k), None))
    for k, n in enumerate(network):
        parameters.append(parameter(f"net_scale[{k + 1}]", n.unit, f"Half-width of the normalisation of "
                                    f"network input {n.name} (> 0)", n.half_width, ("network_scale", k)))
    for k, n in enumerate(network):
        parameters.append(parameter(f"net_centre_at_start[{k + 1}]", "1", f"1: centre the normalisation of {n.name} "
                                    f"on its value at initialization (the operating point), 0: on net_centre[{k + 1}]",
                                    int(n.centre_at_start), ("centre_at_start", k), 0, 1, "Integer"))
    for k, (n, number) in enumerate(zip(network, description.centre_references())):
        parameters.append(parameter(f"net_centre_reference[{k + 1}]", "1", f"i >= 1: centre the normalisation of "
                                    f"{n.name} on output i's reference at every evaluation (the networks follow the "
                                    f"flight); 0: as net_centre_at_start[{k + 1}] says", number,
                                    ("centre_reference", k), 0, len(outputs), "Integer"))
    parameters.append(parameter("measurement", "1", "0: the measured outputs' derivatives are inputs; 1: only the "
                                "outputs are measured, their derivatives estimated by Levant differentiators "
                                "(the derivative inputs are then ignored); 2: every derivative but the highest "
                                "is measured, the highest estimated by a Levant differentiator of the one below "
                                "(an inertial navigation solution)", design["measurement"],
                                ("measurement", None), 0, 2, "Integer"))
    parameters.append(parameter("hysteresis_initial", "1", "sgn_h before the first step: +1 or -1",
                                design["hysteresis_initial"], ("hysteresis_initial", None), -1, 1, "Integer"))
    for j, c in enumerate(commands):
        parameters += [
            parameter(f"{c.name}_min", c.unit, f"Smallest {c.description} the actuator takes", c.minimum,
                      ("command_min", j), None),
            parameter(f"{c.name}_max", c.unit, f"Largest {c.description} the actuator takes", c.maximum,
                      ("command_max", j), None),
            parameter(f"{c.name}_rate_limit", per_second(c.unit, 1), f"Largest rate of the {c.description} "
                      f"(0: none)", c.rate_limit, ("command_rate", j)),
        ]
    # the optional command transform: T_ji takes the law's w_i (a number) to command j, u = T w
    for j, (c, row) in enumerate(zip(commands, design.get("command_transform", ()))):
        for i, (o, value) in enumerate(zip(outputs, row)):
            parameters.append(parameter(f"T_{c.name}_{o.name}", c.unit,
                                        f"Command transform: {c.name} per unit of the law's {o.name} channel "
                                        f"w_{o.name} (u = T w; the law's surfaces are T^T S)",
                                        float(value), ("command_transform", j * len(outputs) + i), None))
    parameters.append(parameter("first_step", "s", "Communication step the rate limits assume before the first "
                                "step (then the host's own)", float(design["first_step"]), ("first_step", None)))
    parameters.append(parameter("max_step", "s", "Largest communication step the design's Phi holds for: a longer "
                                "one widens Phi to Phi h / max_step, with a warning", float(design["max_step"]),
                                ("max_step", None)))
    table = tuple(parameters) + tuple(inputs) + tuple(results)
    return Layout(measured, references, network_names, tuple(c.position for c in commands), table)
