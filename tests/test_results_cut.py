"""Results never lost: the CSV writers leave whole rows, a cut CSV is read up to its last whole row and
said so, a results file is created anew and never written through a link, and `run` probes --out and the
file before any FMU loads.

A file-size limit (RLIMIT_FSIZE, in a child process: Python ignores SIGXFSZ, so the write fails with EFBIG)
stands in for a full disk: both cut a write short at an arbitrary byte.
"""
import os
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from hypersonic_cosim.cli import main
from hypersonic_cosim.master.results import CsvWriter, CutResultsWarning, UnitCsvWriter, open_writer, read_results

SYSTEM = Path(__file__).resolve().parents[1] / "build" / "HypersonicLoop.ssp"
NAMES = ("plant.h", "plant.V", "controller.delta_e")


def _rows(start, count):
    times = np.arange(start, start + count) * 1e-3
    return times, np.column_stack([np.sin(times + k) * 10.0 ** k for k in range(len(NAMES))])


@pytest.mark.parametrize("suffix", [".csv", ".units.csv"])
@pytest.mark.parametrize("limit", [1000, 65536 + 17, 300_001])
def test_a_write_cut_by_a_file_size_limit_leaves_the_last_whole_row(tmp_path, suffix, limit):
    path = tmp_path / f"results{suffix}"
    child = textwrap.dedent(f"""
        import resource, sys
        import numpy as np
        from hypersonic_cosim.master.results import open_writer
        resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
        writer = open_writer({str(path)!r}, {NAMES!r})
        rows = 0
        try:
            for block in range(100):
                times = np.arange(block * 1000, block * 1000 + 1000) * 1e-3
                writer.record(times, np.column_stack([np.sin(times + k) * 10.0 ** k for k in range(3)]))
                rows += 1000
        except OSError as error:
            print(rows, error.errno)
        finally:
            writer.close()
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    rows, errno = map(int, done.stdout.split())
    assert errno == 27  # EFBIG: the cut happened
    data = path.read_bytes()
    assert data.endswith(b"\n") and len(data) <= limit
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a whole file: no warning
        table = read_results(path) if rows else None
    if rows:  # every whole block handed over is there, bit for bit, and nothing of the cut one
        times, values = _rows(0, rows)
        assert len(table) == rows
        assert np.array_equal(table["time"], times) and np.array_equal(table["plant.V"], values[:, 1])


@pytest.mark.parametrize("writer", [CsvWriter, UnitCsvWriter])
def test_a_cut_csv_is_read_up_to_its_last_whole_row_with_a_warning(tmp_path, writer):
    suffix = ".units.csv" if writer is UnitCsvWriter else ".csv"
    path = tmp_path / f"r{suffix}"
    out = writer(path, NAMES)
    out.record(*_rows(0, 2432))
    out.close()
    whole = path.read_bytes()
    path.write_bytes(whole[:-25])  # a cut in the last row
    with pytest.warns(CutResultsWarning, match=r"cut in a row: read up to its last whole row \(2431 rows"):
        table = read_results(path)
    times, values = _rows(0, 2431)
    assert np.array_equal(table["time"], times) and np.array_equal(table["controller.delta_e"], values[:, 2])


def test_convert_converts_the_whole_rows_of_a_cut_csv_and_says_so(tmp_path, capsys):
    source = tmp_path / "r.csv"
    out = CsvWriter(source, NAMES)
    out.record(*_rows(0, 2432))
    out.close()
    source.write_bytes(source.read_bytes()[:-7])
    assert main(["convert", str(source), str(tmp_path / "r.arrows")]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "warning:" in captured.err and "2431 rows" in captured.err
    assert captured.out.startswith("2431 rows -> ")
    assert len(read_results(tmp_path / "r.arrows")) == 2431


@pytest.mark.parametrize("suffix", [".arrows", ".csv", ".units.csv"])
def test_a_writer_refuses_a_symbolic_link_and_leaves_its_target(tmp_path, suffix):
    target = tmp_path / "elsewhere.txt"
    target.write_text("precious")
    link = tmp_path / f"results{suffix}"
    link.symlink_to(target)
    with pytest.raises(ValueError, match="is a symbolic link"):
        open_writer(link, NAMES)
    assert target.read_text() == "precious" and link.is_symlink()


def test_a_writer_creates_its_file_anew_so_a_hard_link_keeps_the_old_rows(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text("old\n")
    os.link(path, tmp_path / "kept.csv")
    writer = open_writer(path, NAMES)
    writer.record(*_rows(0, 3))
    writer.close()
    assert (tmp_path / "kept.csv").read_text() == "old\n" and len(read_results(path)) == 3


def _run_refused(argv, capsys):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("hypersonic-cosim: refused: --out "), err
    return err


@pytest.mark.parametrize("format, suffix", [("arrow", ".arrows"), ("csv", ".csv"), ("csv-units", ".units.csv")])
def test_run_refuses_a_link_at_the_results_path_before_any_fmu_loads(tmp_path, capsys, no_fmu_loaded, format,
                                                                       suffix):
    target = tmp_path / "elsewhere"
    target.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    (out / f"results{suffix}").symlink_to(target)
    err = _run_refused(["run", SYSTEM, "--out", out, "--format", format], capsys)
    assert "is a symbolic link" in err and target.read_text() == "precious"


def test_run_refuses_a_read_only_results_file_in_a_writable_out_before_any_fmu_loads(tmp_path, capsys,
                                                                                       no_fmu_loaded):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("kept\n")
    (out / "results.csv").chmod(0o444)
    err = _run_refused(["run", SYSTEM, "--out", out, "--format", "csv"], capsys)
    assert "is read-only" in err and (out / "results.csv").read_text() == "kept\n"


def test_convert_refuses_a_link_as_its_target_in_one_line(tmp_path, capsys):
    source = tmp_path / "r.csv"
    out = CsvWriter(source, NAMES)
    out.record(*_rows(0, 3))
    out.close()
    target = tmp_path / "elsewhere"
    target.write_text("precious")
    (tmp_path / "r.arrows").symlink_to(target)
    assert main(["convert", str(source), str(tmp_path / "r.arrows")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a symbolic link" in err and target.read_text() == "precious"
