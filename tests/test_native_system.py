"""The systems of native FMUs are generated from ssp/HypersonicLoop (hypersonic_cosim.builder.native_system): the
same SSD but for the components' sources and the system's name, packed with the native FMUs by the build."""
import zipfile

import numpy as np
import pytest
from lxml import etree

from hypersonic_cosim.builder.native_system import native_ssd
from hypersonic_cosim.builder.systems import NATIVE_SYSTEMS, SSP

SOURCE = SSP / "HypersonicLoop" / "SystemStructure.ssd"
ALL = ("HypersonicPlantNative", "ReferenceGeneratorNative", "AdaptiveSlidingControllerNative")


def _differences(source, generated):
    """(tag, attribute, source's value, generated value) of every attribute that differs, elements in document
    order; the trees must have the same elements with the same texts."""
    differences = []
    ours, theirs = list(source.iter()), list(generated.iter())
    assert [e.tag for e in ours] == [e.tag for e in theirs]
    for a, b in zip(ours, theirs):
        assert ((a.text or "").strip(), (a.tail or "").strip()) == ((b.text or "").strip(), (b.tail or "").strip())
        for key in sorted(set(a.attrib) | set(b.attrib)):
            if a.get(key) != b.get(key):
                differences.append((etree.QName(a).localname, key, a.get(key), b.get(key)))
    return differences


@pytest.mark.parametrize("natives", [("HypersonicPlantNative",), ALL], ids=["plant", "all"])
def test_the_generated_ssd_is_the_source_but_for_the_sources_and_the_name(natives):
    source = etree.parse(str(SOURCE)).getroot()
    generated = etree.fromstring(native_ssd(SOURCE, "Generated", natives))
    differences = _differences(source, generated)
    description = source.find("{*}System").get("description")
    twins = {"HypersonicPlantNative": "HypersonicPlant", "ReferenceGeneratorNative": "ReferenceGenerator",
             "AdaptiveSlidingControllerNative": "AdaptiveSlidingController"}
    assert differences == [
        ("SystemStructureDescription", "name", "HypersonicLoop", "Generated"),
        ("System", "description", description,
         f"{description}; generated from HypersonicLoop with the native FMUs {', '.join(natives)}"),
        ("System", "name", "HypersonicLoop", "Generated"),
        *(("Component", "source", f"resources/{twins[n]}.fmu", f"resources/{n}.fmu")
          for n in ("ReferenceGeneratorNative", "AdaptiveSlidingControllerNative", "HypersonicPlantNative")
          if n in natives)]  # the SSD's order of components
    # the components in the SSD's order: reference, controller, plant
    assert [c.get("name") for c in generated.iter("{*}Component")] == ["reference", "controller", "plant"]


def test_a_native_fmu_without_a_twin_in_the_system_is_refused():
    with pytest.raises(ValueError, match="has no component of resources/CoupledMasses.fmu"):
        native_ssd(SOURCE, "Wrong", ("CoupledMassesNative",))
    with pytest.raises(ValueError, match="a native FMU's model name ends with 'Native'"):
        native_ssd(SOURCE, "Wrong", ("HypersonicPlant",))


def test_the_hand_copy_is_gone_and_the_build_packs_the_generated_systems(built_fmus):
    assert not (SSP / "HypersonicLoopNative").exists()
    out = built_fmus["HypersonicPlant.fmu"].parent
    for name, source, natives in NATIVE_SYSTEMS:
        ssp = out / f"{name}.ssp"
        if not all(f"{n}.fmu" in built_fmus for n in natives):  # the native controller may not be built yet
            assert not ssp.exists()
            continue
        with zipfile.ZipFile(ssp) as archive:
            names = set(archive.namelist())
            packed = archive.read("SystemStructure.ssd")
        assert packed == native_ssd(SSP / source / "SystemStructure.ssd", name, natives)
        sources = {c.get("source") for c in etree.fromstring(packed).iter("{*}Component")}
        assert sources <= names and {f"resources/{n}.fmu" for n in natives} <= sources
        assert {"resources/plant.ssv", "resources/controller.ssv", "resources/reference.ssv"} <= names


#: the all-native loop against the pythonfmu loop, per signal, in units of its largest magnitude over the 60 s:
#: measured 3.0e-14 (plant.delta_e_actual; the native plant's rounding, the same as with the native plant alone:
#: the native reference generator is equal to the bit and the native controller adds nothing measurable)
LOOP_AGREEMENT = 1e-12


def test_the_all_native_loop_gives_the_pythonfmu_loops_results(built_fmus, paper_run):
    from hypersonic_cosim.master import simulate_ssp

    if "AdaptiveSlidingControllerNative.fmu" not in built_fmus:
        pytest.skip("the native controller is not built: HypersonicLoopAllNative.ssp is not packed")
    native = simulate_ssp(built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoopAllNative.ssp"))
    assert native.dtype.names == paper_run.dtype.names and len(native) == len(paper_run) == 60_001
    # u_bar multiplies S / ||S||: where the blend's surfaces start, ||S|| is rounding (1e-14 ft/s3), the
    # direction noise and u_bar undefined (the command u_bar S / Phi is 1e-16 there); it is judged where S is
    defined = {name: slice(None) for name in paper_run.dtype.names}
    defined["controller.u_bar"] = paper_run["controller.S_norm"] > 1e-9
    worst = {name: float(np.max(np.abs(native[name][k] - paper_run[name][k]))
                         / max(np.max(np.abs(paper_run[name])), 1e-300)) for name, k in defined.items()}
    assert max(worst.values()) <= LOOP_AGREEMENT, sorted(worst.items(), key=lambda item: -item[1])[:3]
