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
naming its variables.
"""
from collections import defaultdict
from typing import NamedTuple

from .errors import SystemDescriptionError

#: the orders a communication point's gets and sets can take
ALGORITHMS = ("gauss-seidel", "jacobi")


class Batch(NamedTuple):
    kind: str            #: "get" or "set"
    component: str
    variables: tuple     #: variable names, in the order of the transfer


def _dependencies(model_description):
    """{output name: the input names it depends on within a step}, in the model description's order."""
    inputs = tuple(v.name for v in model_description.modelVariables if v.causality == "input")
    result = {}
    for unknown in model_description.outputs:
        deps = unknown.dependencies
        result[unknown.variable.name] = inputs if deps is None else tuple(d.name for d in deps)
    return result


def plan(components, model_descriptions, connections, algorithm="gauss-seidel"):
    """The batches of one propagation, in order; ``components`` in the SSD's order."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm {algorithm!r} is not gauss-seidel or jacobi")
    successors = defaultdict(dict)  # an ordered set: the same plan in every process, whatever the hash seed
    nodes = []
    for c in components:
        dependencies = _dependencies(model_descriptions[c])
        nodes += [("get", c, o) for o in dependencies]
        for output, inputs in dependencies.items():
            for i in inputs:
                successors[("set", c, i)][("get", c, output)] = None
    for connection in connections:
        end = ("set", *connection.end)
        nodes.append(end)
        successors[("get", *connection.start)][end] = None
    if algorithm == "jacobi":
        order = [n for n in nodes if n[0] == "get"] + [n for n in nodes if n[0] == "set"]
        return _batches(order, {n: 0 if n[0] == "get" else 1 for n in nodes})
    level = _levels(nodes, successors)
    position = {c: i for i, c in enumerate(components)}
    return _batches(sorted(nodes, key=lambda n: (level[n], n[0] == "set", position[n[1]])), level)


def _levels(nodes, successors):
    """Longest-path level of every node (Kahn's algorithm); raises on a cycle."""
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
        loop = sorted(f"{c}.{v}" for kind, c, v in nodes if incoming[(kind, c, v)] > 0)
        raise SystemDescriptionError(f"algebraic loop through direct feedthrough: {', '.join(loop)}")
    return level


def _batches(order, level):
    batches = []
    for kind, component, variable in order:
        key = (level[(kind, component, variable)], kind, component)
        if batches and batches[-1][0] == key:
            batches[-1][1].append(variable)
        else:
            batches.append((key, [variable]))
    return [Batch(kind, component, tuple(variables)) for (_, kind, component), variables in batches]
