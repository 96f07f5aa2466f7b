"""Bad input to the command line: exit code 2 and one line naming what is wrong, before any FMU is loaded.

Each case spoils one thing of a copy of the paper system (its SSD, a parameter
file, the archive, an FMU inside it, an option) and runs ``hypersonic-cosim
run`` in process: nothing may be instantiated (``no_fmu_loaded``), nothing
written, and standard error must be exactly one line holding the expected
words. A traceback, a second line or an FMU loaded fails the case.
"""
import subprocess
import sys
import time
import warnings
import zipfile
from pathlib import Path

import fmpy.fmi2
import pytest
from lxml import etree

from cli_support import refused
from hypersonic_cosim.master.ssd import NS
from ssp_support import connection_to, edit_ssd, rebuilt_fmu

PLANT_FMU = "resources/HypersonicPlant.fmu"


def pack(folder, archive, replace=None, compression=zipfile.ZIP_DEFLATED):
    """Zip ``folder`` into the .ssp ``archive``; ``replace`` {entry: bytes} overrides entries' contents."""
    replace = replace or {}
    with zipfile.ZipFile(archive, "w", compression) as z:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                name = path.relative_to(folder).as_posix()
                z.writestr(name, replace.get(name, path.read_bytes()))
    return archive


def _base_unit(root, name):
    return root.find(f"ssd:Units/ssc:Unit[@name='{name}']/ssc:BaseUnit", NS)


def _algorithm(root):
    return root.find(".//osp:FixedStepAlgorithm", NS)


def _set(element_of, **attributes):
    def change(root):
        for key, value in attributes.items():
            element_of(root).set(key, value)
    return change


def _drop(element_of, attribute):
    return lambda root: element_of(root).attrib.pop(attribute)


def _experiment(root):
    return root.find("ssd:DefaultExperiment", NS)


def _transformation(factor):
    def change(root):
        connection = connection_to(root, "controller", "V")
        etree.SubElement(connection, f"{{{NS['ssc']}}}LinearTransformation", factor=factor)
    return change


def _no_components(root):
    system = root.find("ssd:System", NS)
    for tag in ("ssd:Elements", "ssd:Connections"):
        system.remove(system.find(tag, NS))


def _inline_reference_value(value):
    def change(root):
        bindings = root.find(".//ssd:Component[@name='reference']/ssd:ParameterBindings", NS)
        binding = etree.SubElement(bindings, f"{{{NS['ssd']}}}ParameterBinding")
        values = etree.SubElement(binding, f"{{{NS['ssd']}}}ParameterValues")
        parameter_set = etree.SubElement(values, f"{{{NS['ssv']}}}ParameterSet", version="1.0", name="inline")
        parameters = etree.SubElement(parameter_set, f"{{{NS['ssv']}}}Parameters")
        parameter = etree.SubElement(parameters, f"{{{NS['ssv']}}}Parameter", name="V_0")
        etree.SubElement(parameter, f"{{{NS['ssv']}}}Real", value=value)
    return change


SSD_CASES = {
    "unit factor 0": (_set(lambda r: _base_unit(r, "ft"), factor="0"), "Unit 'ft': factor 0 defines no unit"),
    "unit factor INF": (_set(lambda r: _base_unit(r, "ft"), factor="INF"), "Unit 'ft': factor='INF' is not finite"),
    "unit offset NaN": (_set(lambda r: _base_unit(r, "rad"), offset="NaN"), "Unit 'rad': offset='NaN' is not finite"),
    "stop time INF": (_set(_experiment, stopTime="INF"), "DefaultExperiment: stopTime='INF' is not finite"),
    "start time NaN": (_set(_experiment, startTime="NaN"), "DefaultExperiment: startTime='NaN' is not finite"),
    "no baseStepSize": (_drop(_algorithm, "baseStepSize"),
                        "osp:FixedStepAlgorithm: attribute baseStepSize is missing"),
    "baseStepSize not a number": (_set(_algorithm, baseStepSize="1 ms"),
                                  "osp:FixedStepAlgorithm: baseStepSize='1 ms' is not a number"),
    "baseStepSize 0": (_set(_algorithm, baseStepSize="0"), "baseStepSize=0.0 must be > 0"),
    "transformation factor NaN": (_transformation("NaN"),
                                  "Connection plant.V_measured -> controller.V: LinearTransformation: factor='NaN'"),
    "no components": (_no_components, "has no components: nothing to run"),
    "ModelExchange component": (_set(lambda r: r.find(".//ssd:Component[@name='plant']", NS),
                                     implementation="ModelExchange"),
                                "Component 'plant': implementation 'ModelExchange': this master runs FMUs as "
                                "co-simulation only"),
    "inline value NaN": (_inline_reference_value("NaN"), "Parameter 'V_0': nan is not finite"),
    "inline value 1e999": (_inline_reference_value("1e999"), "Parameter 'V_0': inf is not finite"),
    "billion laughs": (None, "has a document type declaration (DOCTYPE)"),
}

_LAUGHS = b"""<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
<!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">]>
"""


@pytest.mark.parametrize("case", SSD_CASES)
def test_a_spoilt_system_description_is_refused_in_one_line(system_folder, no_fmu_loaded, capsys, case):
    change, expected = SSD_CASES[case]
    ssd = system_folder / "SystemStructure.ssd"
    if change is None:  # entities: declared in front of the real document
        text = ssd.read_bytes().split(b"?>", 1)[1]
        ssd.write_bytes(_LAUGHS + text.replace(b'name="HypersonicLoop"', b'name="&lol4;"', 1))
    else:
        edit_ssd(system_folder, change)
    refused(["run", system_folder, "--stop-time", "0.01", "--out", system_folder.parent / "out"], capsys, expected)
    assert not (system_folder.parent / "out" / "results.arrows").exists()


PARAMETER_FILE_CASES = {
    "Real NaN": ('<ssv:Real value="15.0"', '<ssv:Real value="NaN"', "Parameter 'trim_mach': nan is not finite"),
    "Real 1e999": ('<ssv:Real value="15.0"', '<ssv:Real value="1e999"', "Parameter 'trim_mach': inf is not finite"),
    "Integer beyond 32 bits": ('<ssv:Integer value="0"', '<ssv:Integer value="4294967296"',
                               "'4294967296' is not a valid value of the atomic type 'xs:int'"),
    "duplicate name": ('<ssv:Parameter name="trim_altitude">', '<ssv:Parameter name="trim_mach">',
                       "Parameter 'trim_mach': duplicate parameter name in one parameter set (also at line 4)"),
    "external entity": ("<ssv:ParameterSet", '<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>'
                                             "<ssv:ParameterSet", "has a document type declaration (DOCTYPE)"),
}


@pytest.mark.parametrize("case", PARAMETER_FILE_CASES)
def test_a_spoilt_parameter_file_is_refused_in_one_line(system_folder, no_fmu_loaded, capsys, case):
    old, new, expected = PARAMETER_FILE_CASES[case]
    ssv = system_folder / "resources" / "plant.ssv"
    text = ssv.read_text()
    assert old in text
    ssv.write_text(text.replace(old, new, 1))
    refused(["run", system_folder, "--stop-time", "0.01", "--out", system_folder.parent / "out"], capsys,
            "plant.ssv:", expected)


OPTION_CASES = {
    "stop time inf": (["--stop-time", "inf"], "stop time = inf s is not finite"),
    "stop time 1e999": (["--stop-time", "1e999"], "stop time = inf s is not finite"),
    "step NaN": (["--step", "nan"], "step size = nan s is not finite"),
    "step negative": (["--step=-1e-3"], "step size = -0.001 s must be > 0"),
    "step zero": (["--step", "0"], "step size = 0.0 s must be > 0"),
    "step infinite": (["--step", "inf"], "step size = inf s is not finite"),
    "step longer than the span": (["--stop-time", "0.01", "--step", "0.1"], "is not a whole number (>= 1) of 0.1 s"),
    "stop within rounding of start": (["--stop-time", "1e-15"], "is not a whole number (>= 1) of 0.001 s steps"),
    "stop before start": (["--start-time", "1", "--stop-time", "0.5"], "is not a whole number (>= 1)"),
    "output interval not a multiple": (["--stop-time", "0.01", "--output-interval", "0.0015"],
                                       "output interval = 0.0015 s is not a whole number"),
    "set NaN": (["--set", "reference.V_0=nan"], "parameter override 'reference.V_0': nan is not finite"),
    "set inf": (["--set", "reference.V_0=-inf"], "parameter override 'reference.V_0': -inf is not finite"),
    "set 1e999": (["--set", "reference.V_0=1e999"], "parameter override 'reference.V_0': inf is not finite"),
    "set Integer beyond 32 bits": (["--set", "plant.coefficient_set=4294967296"],
                                   "4294967296 is not a 32-bit Integer"),
    "set an output": (["--set", "plant.V=1"], "the FMU of 'plant' has no parameter or input 'V'"),
    "set without value": (["--set", "plant.mass"], "'plant.mass' is not component.variable=value"),
    "set outside min/max": (["--set", "plant.coefficient_set=7"], "is outside the range of 'coefficient_set'"),
    "unknown option": (["--speed", "1"], "unrecognized arguments: --speed 1"),
    "option not a number": (["--stop-time", "ten"], "invalid float value: 'ten'"),
    "unknown algorithm": (["--algorithm", "newton"], "invalid choice: 'newton'"),
    "run without campaign": (["--run", "3"], "--from-campaign and --run go together"),
}


@pytest.mark.parametrize("case", OPTION_CASES)
def test_a_bad_option_is_refused_in_one_line(system_folder, no_fmu_loaded, capsys, case):
    options, expected = OPTION_CASES[case]
    refused(["run", system_folder, *options, "--out", system_folder.parent / "out"], capsys, expected)


def test_results_folder_that_is_a_file_is_refused_before_any_fmu(system_folder, no_fmu_loaded, capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    refused(["run", system_folder, "--stop-time", "0.01", "--out", target], capsys,
            f"--out '{target}': cannot write results there")


def _unwritable_folder(tmp_path):
    """A folder this user cannot create files in: a read-only one, or /sys where permissions do not stop it."""
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    try:
        (locked / "probe").touch()
    except PermissionError:
        return locked
    return Path("/sys")  # root: a kernel filesystem takes no new files even from root


def test_unwritable_results_folder_is_refused_before_any_fmu(system_folder, no_fmu_loaded, capsys, tmp_path):
    folder = _unwritable_folder(tmp_path)
    refused(["run", system_folder, "--stop-time", "0.01", "--out", folder / "out"], capsys,
            f"--out '{folder / 'out'}': cannot write results there")


# -- archives -------------------------------------------------------------------------------------------------------
def _zeros_entry(archive, name, size, level=1):
    """Add ``size`` zero bytes as the deflated entry ``name``: a compression bomb of ratio about 1000."""
    with zipfile.ZipFile(archive, "a", zipfile.ZIP_DEFLATED, compresslevel=level) as z, \
            z.open(name, "w", force_zip64=True) as entry:
        chunk = bytes(min(size, 1 << 24))
        for _ in range(size // len(chunk)):
            entry.write(chunk)


def _flip_a_byte_of(archive, name):
    """Corrupt one byte in the middle of the stored entry ``name`` (its CRC no longer matches)."""
    with zipfile.ZipFile(archive) as z:
        info = z.getinfo(name)
    data = bytearray(archive.read_bytes())
    with archive.open("rb") as handle:
        handle.seek(info.header_offset + 26)
        name_length, extra_length = int.from_bytes(handle.read(2), "little"), int.from_bytes(handle.read(2), "little")
    data[info.header_offset + 30 + name_length + extra_length + info.compress_size // 2] ^= 0xFF
    archive.write_bytes(bytes(data))


def _duplicate(archive, name):
    with zipfile.ZipFile(archive) as z:
        data = z.read(name)
    with warnings.catch_warnings(), zipfile.ZipFile(archive, "a") as z:
        warnings.simplefilter("ignore")  # zipfile warns of the duplicate it is asked to write
        z.writestr(name, data)


def _truncate(archive):
    archive.write_bytes(archive.read_bytes()[: archive.stat().st_size // 2])


ARCHIVE_CASES = {
    "not a zip": (lambda a: a.write_bytes(b"SSP? no: plain bytes"), "not a zip archive (damaged or truncated?)"),
    "truncated": (_truncate, "not a zip archive (damaged or truncated?)"),
    "bad CRC": (lambda a: _flip_a_byte_of(a, PLANT_FMU),
                f"archive entry '{PLANT_FMU}' cannot be read: Bad CRC-32"),
    "duplicate entry": (lambda a: _duplicate(a, "resources/plant.ssv"),
                        "archive entry 'resources/plant.ssv' appears twice"),
    "compression bomb": (lambda a: _zeros_entry(a, "resources/zeros.bin", 64 * 2**20),
                         "archive entry 'resources/zeros.bin' unpacks"),
}


@pytest.mark.parametrize("case", ARCHIVE_CASES)
def test_a_spoilt_archive_is_refused_in_one_line(system_folder, no_fmu_loaded, capsys, tmp_path, case):
    spoil, expected = ARCHIVE_CASES[case]
    archive = pack(system_folder, tmp_path / "HypersonicLoop.ssp", compression=zipfile.ZIP_STORED)
    spoil(archive)
    refused(["run", archive, "--stop-time", "0.01", "--out", tmp_path / "out"], capsys, str(archive), expected)


#: runs the command of its arguments, passes on its standard error and exit code, prints its peak RSS [kB]
_PEAK_OF_CHILD = ("import resource, subprocess, sys; done = subprocess.run(sys.argv[1:], capture_output=True, "
                  "text=True); sys.stderr.write(done.stderr); "
                  "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(done.returncode)")


def test_a_one_gigabyte_bomb_is_refused_quickly_in_little_memory(system_folder, tmp_path):
    """The SSD itself 1 GiB of zeros in a few MB: refused from the archive's directory, nothing inflated."""
    archive = tmp_path / "bomb.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        for path in (system_folder / "resources").iterdir():
            if path.suffix != ".fmu":  # the parameter sets: the FMUs would only make the archive larger
                z.write(path, f"resources/{path.name}")
    _zeros_entry(archive, "SystemStructure.ssd", 2**30)
    assert archive.stat().st_size < 8 * 2**20
    started = time.perf_counter()
    # through a process of its own whose only child is the run: RUSAGE_CHILDREN here would be the largest
    # of every child this test session has waited for
    result = subprocess.run([sys.executable, "-c", _PEAK_OF_CHILD, Path(sys.executable).with_name("hypersonic-cosim"),
                             "run", archive, "--out", tmp_path / "out"], capture_output=True, text=True, timeout=120)
    elapsed = time.perf_counter() - started
    peak = int(result.stdout) * 1024  # kB on Linux
    print(f"refused in {elapsed:.2f} s at {peak / 1e6:.0f} MB peak")
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "'SystemStructure.ssd' unpacks" in result.stderr, result.stderr
    assert peak < 300 * 2**20, peak
    assert elapsed < 30.0


# -- FMUs inside the system -------------------------------------------------------------------------------------------
def _rebuilt(change):
    """Spoil an FMU by passing its entries through ``change({name: bytes})``."""
    return lambda fmu: fmu.write_bytes(rebuilt_fmu(fmu, change))


def _model_description(change):
    return _rebuilt(lambda entries: {**entries, "modelDescription.xml": change(entries["modelDescription.xml"])})


def _without(prefix):
    return _rebuilt(lambda entries: {n: d for n, d in entries.items() if not n.startswith(prefix)})


def _zero_factor(xml):
    root = etree.fromstring(xml)
    root.find("UnitDefinitions/Unit[@name='ft']/BaseUnit").set("factor", "0")
    return etree.tostring(root)


FMU_CASES = {
    "not a zip": (lambda fmu: fmu.write_bytes(b"an FMU? no: plain bytes"), "not an FMU (a zip archive)"),
    "no modelDescription.xml": (_without("modelDescription.xml"), "not an FMU: no modelDescription.xml at its root"),
    "FMI 3.0": (_model_description(lambda x: x.replace(b'fmiVersion="2.0"', b'fmiVersion="3.0"')),
                "the FMU declares fmiVersion '3.0', this master runs FMI 2.0"),
    "FMI 1.0": (_model_description(lambda x: x.replace(b'fmiVersion="2.0"', b'fmiVersion="1.0"')),
                "the FMU declares fmiVersion '1.0', this master runs FMI 2.0"),
    "no fmiVersion": (_model_description(lambda x: x.replace(b'fmiVersion="2.0"', b"", 1)),
                      "the FMU declares no fmiVersion, this master runs FMI 2.0"),
    "no binary for this platform": (_without("binaries/"), "no binary for this platform: the FMU has no "
                                                           "binaries/linux64/HypersonicPlant.so"),
    "schema violation": (_model_description(lambda x: x.replace(b'guid="', b'guide="', 1)),
                         "modelDescription.xml is not a valid FMI model description"),
    "DOCTYPE": (_model_description(lambda x: x.replace(b"<fmiModelDescription", b"<!DOCTYPE fmi [<!ENTITY e "
                                                                                b"SYSTEM '/etc/passwd'>]>"
                                                                                b"<fmiModelDescription", 1)),
                "modelDescription.xml: has a document type declaration"),
    "unit factor 0": (_model_description(_zero_factor), "unit 'ft' has BaseUnit factor 0.0"),
    "compression bomb": (lambda fmu: _zeros_entry(fmu, "resources/zeros.bin", 64 * 2**20),
                         "archive entry 'resources/zeros.bin' unpacks"),
}


@pytest.mark.parametrize("case", FMU_CASES)
def test_a_spoilt_fmu_is_refused_in_one_line_before_any_is_loaded(system_folder, no_fmu_loaded, capsys, case):
    spoil, expected = FMU_CASES[case]
    spoil(system_folder / PLANT_FMU)
    refused(["run", system_folder, "--stop-time", "0.01", "--out", system_folder.parent / "out"], capsys,
            f"component 'plant' ({PLANT_FMU})", expected)


def test_a_binary_that_does_not_load_is_refused_before_any_fmu_is_instantiated(system_folder, capsys, monkeypatch):
    """Only loading can tell: every library is loaded before the first instance is made."""
    instantiated = []
    monkeypatch.setattr(fmpy.fmi2.FMU2Slave, "instantiate", lambda *a, **k: instantiated.append(a))
    spoil = _rebuilt(lambda entries: {**entries, "binaries/linux64/HypersonicPlant.so": b"\x7fELF no"})
    spoil(system_folder / PLANT_FMU)
    cwd = Path.cwd()
    refused(["run", system_folder, "--stop-time", "0.01", "--out", system_folder.parent / "out"], capsys,
            f"component 'plant' ({PLANT_FMU}): its binary cannot be loaded: ")
    assert not instantiated
    assert Path.cwd() == cwd  # fmpy leaves a failed load in the (removed) binaries folder: we go back


def test_a_results_path_that_is_a_folder_is_refused(system_folder, no_fmu_loaded, capsys, tmp_path):
    (tmp_path / "out" / "results.arrows").mkdir(parents=True)
    refused(["run", system_folder, "--stop-time", "0.01", "--out", tmp_path / "out"], capsys,
            "results.arrows there is not a file")


@pytest.mark.parametrize("options, expected", [
    (["--step", "5e-324"], "step size = 5e-324 s is below the resolution of a double at t = 60.0 s"),
    (["--step", "1e-300"], "step size = 1e-300 s is below the resolution of a double at t = 60.0 s"),
    (["--set", "plant.coefficient_set=true"], "True is a Boolean, not a value of the Integer variable"),
    (["--set", "plant.beta_c=0.5"], "parameter override 'plant.beta_c': the input is driven by "),
])
def test_more_values_that_cannot_run(system_folder, no_fmu_loaded, capsys, options, expected):
    refused(["run", system_folder, *options, "--out", system_folder.parent / "out"], capsys, expected)
