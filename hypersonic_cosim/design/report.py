"""``hypersonic-cosim design DESCRIPTION --step H --algorithm ORDER``: the procedure's report.

The description's ``[plant]`` table says what is known of the plant (:mod:`.knowledge`); its ``[design]``
constants are checked and a [design] proposal printed, each constant with its unit and its reason. Where the
gain B is too ill-conditioned for the theorem and a nominal B is known (sampled), the proposal includes the
command transform T = B0^(-1/2) and the constants for it.
"""
from pathlib import Path

from hypersonic_cosim.fmu_controller.description import load_description
from hypersonic_cosim.fmu_controller.variables import controller_table

from .knowledge import KnowledgeError, per_channel, plant_knowledge
from .procedure import design, propose_transform

#: the exit codes: every condition met; a condition broken (the report says which, and proposes)
MET, BROKEN = 0, 1


def _units(description):
    """{design key: unit} from the controller's parameters (per-output keys by their first output's)."""
    table = {v.name: v.unit for v in controller_table(description).table}
    first = description.outputs[0].name
    keys = {"lambda": f"lambda_{first}"}
    return {key: table.get(keys.get(key, key), "") for key in ("b", "eps_mu", "delta_mu", "Delta", "mu_initial",
                                                                "Phi", "lambda")}


def _value(value):
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value)


def _section(description, knowledge, step, order, plant, units):
    m = len(description.outputs)
    references = per_channel(plant, "reference_bound", m) if "reference_bound" in plant else (0.0,) * m
    tolerance = per_channel(plant, "tolerance", m) if "tolerance" in plant else None
    result = design(description, knowledge, step, order, references, tolerance)
    k = knowledge
    lines = [f"plant: {k.source}",
             f"  the gain the law sees: lambda((A + A^T)/2) in [{k.sym_eig_min:.4g}, {k.sym_eig_max:.4g}], "
             f"sigma_max {k.sigma_max:.4g}, condition number {k.condition:.3g}, spread over S's directions "
             f"{k.spread:.4g} [{units['b']}]",
             f"  the drift it sees, sup |f_i|: {', '.join(f'{v:.4g}' for v in k.drift_bound)}; the references' "
             f"sup |y_d^(r)|: {', '.join(f'{v:.4g}' for v in references)}", ""]
    lines.append(f"  {'key':<12}{'proposed':>12}{'description':>14}  {'unit':<14}{'verdict':<9} reason")
    for f in result.findings:
        unit = units.get(f.key.partition("[")[0]) or "1"
        lines.append(f"  {f.key:<12}{_value(f.proposed):>12}{_value(f.current):>14}  {unit:<14}{f.verdict:<9} "
                     f"{f.reason}")
    if result.largest_step:
        lines.append("  the description's constants allow steps up to " + ", ".join(
            f"{h * 1e3:.3g} ms {o}" for o, h in result.largest_step.items()) + " (the step rule)")
    return lines, result


def design_report(path, step, order):
    """(the report's text, exit code) for the description at ``path``."""
    import tomllib
    path = Path(path)
    description = load_description(path)
    with path.open("rb") as handle:
        plant = tomllib.load(handle).get("plant")
    if plant is None:
        raise KnowledgeError(f"{path}: no [plant] table: say what is known of the plant (function = "
                             f"'module:function' to sample, or bounds: docs/exporter.md)")
    units = _units(description)
    header = [f"{description.model_name} ({path.name}) for a {step * 1e3:g} ms {order} host", ""]
    lines, result = _section(description, plant_knowledge(plant, description, path.parent), step, order, plant,
                             units)
    proposal = result.proposal
    transform = None
    if not proposal and result.knowledge.nominal_gain and "command_transform" not in description.design:
        transform = propose_transform(result.knowledge.nominal_gain)
    if transform is not None:
        import dataclasses
        transformed = dataclasses.replace(description, design={**description.design, "command_transform": transform})
        more, result = _section(transformed, plant_knowledge(plant, transformed, path.parent), step, order, plant,
                                units)
        lines += ["", f"with command_transform = {transform} (B0^(-1/2), B0 the gain at the workspace's centre):",
                  *more]
        proposal = {"command_transform": transform, **result.proposal} if result.proposal else {}
    if proposal:
        lines += ["", "[design] proposed (the constants above; the others as the description has them):"]
        lines += [f"{key} = {_value(value)}" for key, value in proposal.items()]
    met = proposal and not result.breaks and transform is None
    return "\n".join(header + lines) + "\n", MET if met else BROKEN
