"""A run whose results cannot fit is refused before any FMU loads, naming the sizes (was: 16.5 GB written in
ten minutes of a --stop-time 1e12 run before anyone noticed, or a MemoryError in memory)."""
import pytest

from hypersonic_cosim.cli import main
from hypersonic_cosim.master import SystemDescriptionError, simulate_ssp


@pytest.fixture(scope="module")
def system(built_fmus):
    return built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoopAllNative.ssp")


def test_results_larger_than_memory_are_refused(system):
    with pytest.raises(SystemDescriptionError, match=r"^the results would take .* GB of memory \(1000000000002 rows "
                                                     r"x 51 values\), more than this machine's"):
        simulate_ssp(system, stop_time=1e9)


def test_results_larger_than_the_disk_are_refused_and_nothing_is_written(system, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(system), "--stop-time", "1e12", "--out", str(out)]) == 2
    message = capsys.readouterr().err
    assert message.startswith("hypersonic-cosim: refused: the results would take up to ") and message.count("\n") == 1
    assert "rows x 51 values), and" in message and "GB free: record fewer signals" in message
    assert not (out / "results.arrows").exists()


def test_the_room_is_counted_with_the_formats_bytes_a_value(system, tmp_path):
    """A CSV value takes up to 25 bytes, an Arrow value 8: a run that fits as Arrow may not fit as CSV."""
    from hypersonic_cosim.master.simulation import _check_room
    _check_room(10, 10, tmp_path / "r.arrows", None, False)
    with pytest.raises(SystemDescriptionError, match=r"up to 2\.5e\+0?\d* GB \(10000000000 rows x 10 values\)"):
        _check_room(10_000_000_000, 10, tmp_path / "r.csv", None, False)
