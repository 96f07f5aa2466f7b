"""Units and descriptions in every results file: Arrow field metadata, the CSV with units, the plain CSV.

The reference for a signal's unit is its FMU's modelDescription.xml, parsed here with ElementTree (the
variable's unit attribute, else its declared type's), not through the master's own reading of it.
"""
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.master import formats, read_results, simulate_ssp
from hypersonic_cosim.master.results import Signal, open_writer, read_signals
from hypersonic_cosim.master.ssd import read_system


@pytest.fixture(scope="module")
def system(built_fmus):
    return next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")


def _declared(fmu):
    """{variable: (unit, description, causality)} of an FMU, from its modelDescription.xml."""
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    types = {t.get("name"): (t[0].get("unit") or "") for t in root.iter("SimpleType")}
    declared = {}
    for variable in root.iter("ScalarVariable"):
        kind = variable[0]
        unit = kind.get("unit") or types.get(kind.get("declaredType"), "")
        declared[variable.get("name")] = (unit, variable.get("description") or "", variable.get("causality"))
    return declared


@pytest.fixture(scope="module")
def reference(system, built_fmus):
    """{component.variable: (unit, description, causality)} of every variable of the system's FMUs."""
    out = {}
    for name, component in read_system(system).components.items():
        for variable, declared in _declared(built_fmus[Path(component.source).name]).items():
            out[f"{name}.{variable}"] = declared
    return out


@pytest.fixture(scope="module")
def runs(system, tmp_path_factory):
    """The same short run into each format: {format name: path}."""
    folder = tmp_path_factory.mktemp("units")
    paths = {}
    for record in formats.FORMATS:
        paths[record.name] = folder / f"results{record.suffix}"
        simulate_ssp(system, stop_time=0.05, output_file=paths[record.name], in_memory=False)
    return paths


@pytest.mark.parametrize("format_name", ["arrow", "csv-units"])
def test_units_descriptions_and_causalities_are_the_fmus_own(runs, reference, format_name):
    signals = read_signals(runs[format_name])
    assert signals["plant.alpha"].unit == "rad" and signals["plant.h"].unit == "ft"
    assert signals["controller.delta_e"].unit == "rad" and signals["plant.V"].unit == "ft/s"
    assert signals["time"] == Signal("s", signals["time"].description, "independent")
    names = read_results(runs[format_name]).dtype.names
    assert list(signals) == list(names)
    for name in names[1:]:
        assert tuple(signals[name]) == reference[name], name
    assert sum(bool(signals[n].unit) for n in names) > 40  # not a vacuous comparison of empty units


def test_arrow_fields_carry_the_metadata_for_any_arrow_reader(runs):
    import pyarrow as pa
    with pa.OSFile(str(runs["arrow"]), "rb") as source:
        schema = pa.ipc.open_stream(source).schema
    assert schema.field("plant.alpha").metadata[b"unit"] == b"rad"
    assert schema.field("plant.alpha").metadata[b"causality"] == b"output"
    assert schema.field("plant.alpha").metadata[b"description"] == b"Angle of attack"
    assert schema.field("time").metadata[b"unit"] == b"s"


def test_every_format_holds_the_same_rows(runs):
    arrow = read_results(runs["arrow"])
    for name in ("csv", "csv-units"):
        other = read_results(runs[name])
        assert other.dtype.names == arrow.dtype.names
        assert np.array_equal(other.view(np.float64), arrow.view(np.float64))


def test_the_plain_csv_keeps_the_fmi_cross_check_layout(runs):
    from fmpy.util import read_csv
    path = runs["csv"]
    header = path.read_text().splitlines()[0]
    assert header.split(",")[:2] == ["time", "reference.V_d"] and "[" not in header
    theirs = read_csv(str(path))
    ours = read_results(runs["arrow"])
    assert theirs.dtype.names == ours.dtype.names
    assert np.array_equal(theirs["plant.alpha"], ours["plant.alpha"])
    signals = read_signals(path)  # a plain CSV holds no units: "" for every signal but time
    assert signals["plant.alpha"] == Signal() and signals["time"].unit == "s"


def test_the_unit_csv_header_is_four_lines_a_csv_reader_can_take(runs):
    import csv
    with runs["csv-units"].open(newline="") as handle:
        names, units, causalities, descriptions, first = [next(csv.reader(handle)) for _ in range(5)]
    column = names.index("plant.h")
    assert (units[column], causalities[column], descriptions[column]) == ("ft", "output", "Altitude")
    assert units[0] == "s" and float(first[0]) == 0.0


def test_suffixes_tell_the_formats_apart():
    assert formats.of_path("a/results.units.csv").name == "csv-units"
    assert formats.of_path("RESULTS.UNITS.CSV").name == "csv-units"
    assert formats.of_path("a/results.csv").name == "csv"
    assert formats.of_path("a.units/results.arrows").name == "arrow"
    with pytest.raises(ValueError, match=r"\.units\.csv"):
        formats.of_path("results.txt")


def test_metadata_with_commas_quotes_and_line_breaks_round_trips(tmp_path):
    signals = {"a.x": Signal("ft/s2", 'Lift, "net"\nof drag', "output"), "a.y": ("", "", "parameter")}
    rows = np.arange(6.0).reshape(3, 2)
    for suffix in (".arrows", ".units.csv"):
        writer = open_writer(tmp_path / f"r{suffix}", ["a.x", "a.y"], signals=signals)
        writer.record(np.array([0.0, 0.5, 1.0]), rows)
        writer.close()
        back = read_signals(tmp_path / f"r{suffix}")
        assert back["a.y"] == Signal("", "", "parameter")
        assert back["a.x"].unit == "ft/s2" and back["a.x"].description.startswith('Lift, "net"')
        assert np.array_equal(read_results(tmp_path / f"r{suffix}")["a.x"], rows[:, 0])


def test_converting_carries_the_metadata_where_the_target_holds_it(runs, tmp_path):
    """What the command line's convert does: read the rows and the signals, hand both to the writer."""
    source = runs["arrow"]
    rows, signals = read_results(source), read_signals(source)
    for target in (tmp_path / "c.units.csv", tmp_path / "c.arrows", tmp_path / "c.csv"):
        writer = open_writer(target, rows.dtype.names[1:], signals=signals)
        table = rows.view(np.float64).reshape(len(rows), -1)
        writer.record(table[:, 0], table[:, 1:])
        writer.close()
        assert np.array_equal(read_results(target).view(np.float64), rows.view(np.float64))
    assert read_signals(tmp_path / "c.units.csv") == signals == read_signals(tmp_path / "c.arrows")
    assert read_signals(tmp_path / "c.csv")["plant.h"].unit == ""  # the FMI layout has no place for it


def test_an_arrow_stream_without_metadata_still_reads(tmp_path):
    """A file written before the fields carried units: read, with units "" (and time in s)."""
    import pyarrow as pa
    path = tmp_path / "old.arrows"
    batch = pa.record_batch([pa.array([0.0, 1.0]), pa.array([2.0, 3.0])], names=["time", "plant.h"])
    with pa.OSFile(str(path), "wb") as sink, pa.ipc.new_stream(sink, batch.schema) as writer:
        writer.write_batch(batch)
    assert read_results(path)["plant.h"].tolist() == [2.0, 3.0]
    assert read_signals(path) == {"time": read_signals(path)["time"], "plant.h": Signal()}
    assert read_signals(path)["time"].unit == "s"


def test_a_plain_csv_named_as_one_with_units_is_refused(runs, tmp_path):
    wrong = tmp_path / "plain.units.csv"
    wrong.write_bytes(runs["csv"].read_bytes())
    with pytest.raises(ValueError, match="not a CSV with units"):
        read_results(wrong)
