"""The layer rules of hypersonic_cosim, read from every import in the code (module level and inside functions).

* the FMU packages and the runtime they carry import nothing of the product but the runtime (the FMUs ship
  them alone), and no FMU package imports another (the controller knows no plant);
* the master knows FMI and SSP only: no model, no campaign, no build tooling, no application;
* the build tooling imports no application layer (campaigns, the direct loop, interop, the command line).
"""
import ast
from pathlib import Path

import pytest

from hypersonic_cosim.registry import PACKAGES, PRODUCT

ROOT = Path(__file__).resolve().parents[1]
FMU_PACKAGES = tuple(f"{PRODUCT}.{record.name}" for record in PACKAGES)
APPLICATIONS = tuple(f"{PRODUCT}.{name}" for name in ("campaign", "closed_loop", "interop", "cli"))
#: {layer: what it must not import}
FORBIDDEN = {
    f"{PRODUCT}.master": FMU_PACKAGES + APPLICATIONS + (f"{PRODUCT}.builder", f"{PRODUCT}.registry"),
    f"{PRODUCT}.builder": APPLICATIONS,
    f"{PRODUCT}.fmu_runtime": (PRODUCT,),
}


def _modules():
    """{dotted module name: source file} of the product, FMU packages under their installed names."""
    found = {}
    for path in (ROOT / PRODUCT).rglob("*.py"):
        found[".".join(path.relative_to(ROOT).with_suffix("").parts)] = path
    for record in PACKAGES:
        for path in record.folder().glob("*.py"):
            found[f"{PRODUCT}.{record.name}.{path.stem}"] = path
    return {name.removesuffix(".__init__"): path for name, path in found.items()}


def imports(name, path):
    """Every module ``name``'s source imports, relative imports resolved."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level else ""
            module = ".".join(p for p in (base, node.module) if p)
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def _within(module, prefixes):
    return any(module == p or module.startswith(p + ".") for p in prefixes)


MODULES = _modules()


def test_the_modules_are_found_and_their_imports_read():
    assert f"{PRODUCT}.master.simulation" in MODULES and f"{PRODUCT}.fmu_plant.simulation" in MODULES
    assert f"{PRODUCT}.fmu_plant.dynamics" in imports(f"{PRODUCT}.fmu_plant.simulation",
                                                      MODULES[f"{PRODUCT}.fmu_plant.simulation"])


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_imports_nothing_above_it(layer):
    broken = {name: sorted(m for m in imports(name, path)
                           if _within(m, FORBIDDEN[layer]) and not _within(m, (layer,)))
              for name, path in MODULES.items() if _within(name, (layer,))}
    assert not {k: v for k, v in broken.items() if v}


@pytest.mark.parametrize("record", PACKAGES, ids=lambda r: r.name)
def test_an_fmu_package_imports_only_itself_and_the_runtime(record):
    own = f"{PRODUCT}.{record.name}"
    allowed = (own, f"{PRODUCT}.fmu_runtime", f"{own}.fmi")
    broken = {name: sorted(m for m in imports(name, path) if _within(m, (PRODUCT,) + tuple(
        p.name for p in PACKAGES)) and not _within(m, allowed))
        for name, path in MODULES.items() if _within(name, (own,))}
    assert not {k: v for k, v in broken.items() if v}


def test_a_forbidden_import_is_seen(tmp_path):
    """The rule cannot pass by reading nothing: a master module importing a model is caught."""
    module = tmp_path / "leak.py"
    module.write_text("def f():\n    from ..campaign import engine\n    import hypersonic_cosim.fmu_plant\n")
    found = imports(f"{PRODUCT}.master.leak", module)
    assert _within(f"{PRODUCT}.campaign.engine", [m for m in found if _within(m, FORBIDDEN[f"{PRODUCT}.master"])])
    assert f"{PRODUCT}.fmu_plant" in found
