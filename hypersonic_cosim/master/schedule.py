"""The order in which values travel through the connections at one communication point.

Nodes are variables: every output, and every connected input. Edges run from
an output to the inputs it is connected to, and from an input to the outputs
of the same FMU that depend on it within a step (ModelStructure/Outputs; an
output without a ``dependencies`` attribute depends on every input). A
topological sort gives each node a level; the values then travel level by
level, one batched get or set per FMU and level:

* Gauss-Seidel (default): at t_k every input is set from outputs already
  current at t_k. An FMU whose outputs do not depend on its inputs (the plant,
  the reference) has its outputs read at level 0 and its inputs set last, so
  the controller sees y(t_k), y_d(t_k) and its command u(t_k) drives the plant
  over [t_k, t_k+1] with no delay. Only then does any FMU step.
* Jacobi: every output is read first, every input set after, so an input fed
  through an FMU with direct feedthrough sees the value of the previous
  communication point (one step of delay).

A cycle through direct-feedthrough outputs (an algebraic loop) is refused,
naming one cycle's variables (connected ones only: an output downstream of
the loop is not part of it) and, where the cycle passes through outputs that
declare no dependencies, saying so: pythonfmu writes none, so its FMUs meet
FMI 2.0's default. The system can declare what such an FMU leaves out: the
component annotation read by :mod:`hypersonic_cosim.master.ssd` states that
the component's outputs do not depend on its inputs within a step (its
outputs without ``dependencies`` then depend on none; one that declares a
dependence contradicts the annotation and is refused).
"""
from collections import defaultdict
from typing import NamedTuple

from .errors import SystemDescriptionError

#: the orders a communication point's gets and sets can take
ALGORITHMS = ("gauss-seidel", "jacobi")
#: the type of this master's SSP annotations (ssc:Annotation type, in reverse domain name notation)
ANNOTATION = "org.hypersonic-cosim"
#: the namespace of their elements
ANNOTATION_NAMESPACE = "urn:hypersonic-cosim:ssp:1"


class Batch(NamedTuple):
    kind: str            #: "get" or "set"
    component: str
    variables: tuple     #: variable names, in the order of the transfer


def _dependencies(model_description, independent=False):
    """{output name: (the input names it depends on within a step, whether the model description says so)},
    in the model description's order; ``independent``: the system declares that the outputs of this FMU
    depend on no input (see the module's text)."""
    inputs = () if independent else tuple(v.name for v in model_description.modelVariables
                                          if v.causality == "input")
    result = {}
    for unknown in model_description.outputs:
        deps = unknown.dependencies
        result[unknown.variable.name] = (inputs, False) if deps is None else (tuple(d.name for d in deps), True)
    return result


def plan(components, model_descriptions, connections, algorithm="gauss-seidel", independent=()):
    """The batches of one propagation, in order; ``components`` in the SSD's order; ``independent``: the
    components whose outputs the system declares independent of their inputs within a step."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm {algorithm!r} is not gauss-seidel or jacobi")
    successors = defaultdict(dict)  # an ordered set: the same plan in every process, whatever the hash seed
    nodes = []
    declared = {}  #: (component, output): whether its model description declares its dependencies
    for c in components:
        dependencies = _dependencies(model_descriptions[c], c in independent)
        if c in independent:
            _check_independent(c, dependencies)
        nodes += [("get", c, o) for o in dependencies]
        for output, (inputs, stated) in dependencies.items():
            declared[(c, output)] = stated
            for i in inputs:
                successors[("set", c, i)][("get", c, output)] = None
    for connection in connections:
        end = ("set", *connection.end)
        nodes.append(end)
        successors[("get", *connection.start)][end] = None
    if algorithm == "jacobi":
        order = [n for n in nodes if n[0] == "get"] + [n for n in nodes if n[0] == "set"]
        return _batches(order, {n: 0 if n[0] == "get" else 1 for n in nodes})
    level = _levels(nodes, successors, declared)
    position = {c: i for i, c in enumerate(components)}
    return _batches(sorted(nodes, key=lambda n: (level[n], n[0] == "set", position[n[1]])), level)


def _check_independent(component, dependencies):
    """Refuse the annotation on an FMU that declares an output depending on an input: it contradicts it."""
    for output, (inputs, stated) in dependencies.items():
        if stated and inputs:
            raise SystemDescriptionError(
                f"component {component!r}: the system's annotation declares its outputs independent of its "
                f"inputs within a step, but its model description declares that output {output} depends on "
                f"{', '.join(inputs)}: remove the annotation (the FMU's own declaration is the one that holds)")


def _levels(nodes, successors, declared):
    """Longest-path level of every node (Kahn's algorithm); raises on a cycle, naming one."""
    incoming = defaultdict(int)
    for n in nodes:
        for s in successors[n]:
            incoming[s] += 1
    level = {n: 0 for n in nodes}
    ready = [n for n in nodes if incoming[n] == 0]
    done = 0
    while ready:
        n = ready.pop()
        done += 1
        for s in successors[n]:
            level[s] = max(level[s], level[n] + 1)
            incoming[s] -= 1
            if incoming[s] == 0:
                ready.append(s)
    if done < len(nodes):
        raise SystemDescriptionError(_loop_message(_cycle(nodes, successors, incoming), declared))
    return level


def _cycle(nodes, successors, incoming):
    """One cycle among the nodes Kahn's algorithm left (``incoming`` > 0), as a list of nodes in flow order.

    Every node left has a predecessor left (the one that kept its count above 0), so walking back along
    such predecessors must come round to a node already walked: the walk from there is a cycle. A node
    left downstream of a cycle (an output of the loop's FMU read by nothing) is never on it.
    """
    left = [n for n in nodes if incoming[n] > 0]
    predecessor = {}
    for n in left:
        for s in successors[n]:
            if incoming[s] > 0:
                predecessor.setdefault(s, n)
    walk, seen = [left[0]], {left[0]: 0}
    while predecessor[walk[-1]] not in seen:
        seen[predecessor[walk[-1]]] = len(walk)
        walk.append(predecessor[walk[-1]])
    return walk[seen[predecessor[walk[-1]]]:][::-1]


def _loop_message(cycle, declared):
    """The refusal of an algebraic loop: the cycle, why its FMUs feed through, and the way out."""
    start = cycle.index(min(cycle, key=lambda n: (n[0] != "get", n[1], n[2])))  # the same text in every run
    cycle = cycle[start:] + cycle[:start]
    path = "".join(f"{c}.{v}" + (" -> " if kind == "get" else " => ") for kind, c, v in cycle)
    path += f"{cycle[0][1]}.{cycle[0][2]}"
    undeclared = sorted({c for kind, c, v in cycle if kind == "get" and not declared[(c, v)]})
    text = (f"algebraic loop through direct feedthrough: {path} (-> a connection, => an input an output "
            f"depends on within a step)")
    if not undeclared:
        return text + ": the FMUs declare these dependencies; break the loop in the system's connections"
    names = ", ".join(repr(c) for c in undeclared)
    return (text + f": {names} declare{'s' if len(undeclared) == 1 else ''} no dependencies for "
            f"{'its' if len(undeclared) == 1 else 'their'} outputs, which FMI 2.0 reads as depending on every "
            f"input (pythonfmu writes none); if {'its' if len(undeclared) == 1 else 'their'} outputs do not depend "
            f"on the inputs within a step (a model that "
            f"integrates over the step), say so in the SSD with the annotation <ssc:Annotation type=\"{ANNOTATION}\">"
            f"<hc:Dependencies xmlns:hc=\"{ANNOTATION_NAMESPACE}\" outputsDependOnInputs=\"false\"/> in the "
            f"Component's ssd:Annotations "
            f"(docs/errors.md), or run with --algorithm jacobi (one step of delay)")


def _batches(order, level):
    batches = []
    for kind, component, variable in order:
        key = (level[(kind, component, variable)], kind, component)
        if batches and batches[-1][0] == key:
            batches[-1][1].append(variable)
        else:
            batches.append((key, [variable]))
    return [Batch(kind, component, tuple(variables)) for (_, kind, component), variables in batches]
