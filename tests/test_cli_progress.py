"""Progress of long work (issue 25): a tqdm bar on a terminal, a plain line every ~5 s otherwise, for a run
(simulated time, percent, ETA) and a campaign (runs done, not passed, ETA); Ctrl-C still taken between steps."""
import fcntl
import io
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from hypersonic_cosim import progress as progress_module
from hypersonic_cosim.campaign.engine import CampaignProgress
from hypersonic_cosim.cli import _RunProgress
from hypersonic_cosim.progress import Progress, duration

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
BUILD = Path(__file__).resolve().parents[1] / "build"


class Clock:
    """time.monotonic, moved by the test."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(progress_module.time, "monotonic", clock)
    return clock


class _Interruption:
    requested = False


def test_a_run_writes_a_plain_line_every_5_s_when_stderr_is_no_terminal(clock, monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    show = _RunProgress(_Interruption(), 0.0, 60.0)
    show(0, 600)
    clock.now += 1.0
    show(10, 600)
    assert stream.getvalue() == ""  # nothing in the first 5 s: a short run's stderr holds only its message
    clock.now += 4.0  # 5 s in, 120 of 600 steps: 20 %, at 24 steps/s 480 steps take 20 s
    show(120, 600)
    assert stream.getvalue() == "t = 12 s of 60 s simulated, 20 %, ETA 20 s\n"
    clock.now += 1.0
    show(130, 600)  # under 5 s since the last line
    clock.now += 4.0
    show(600, 600)  # done: the run's own message says it
    assert stream.getvalue().count("\n") == 1


def test_a_run_takes_ctrl_c_between_steps():
    interruption = _Interruption()
    show = _RunProgress(interruption, 0.0, 1.0)
    show(1, 10)
    interruption.requested = True
    with pytest.raises(KeyboardInterrupt):
        show(2, 10)


def test_a_campaign_counts_runs_and_failures_resumed_runs_included(clock):
    stream = io.StringIO()
    shown = CampaignProgress(100, 40)
    shown.shown.stream = stream
    for passed in (True, False, True, True):
        clock.now += 2.0
        shown.update({"passed": passed})
    # 44 of 100 (40 resumed), 4 made here in 8 s: 56 to go take 112 s; a line at 6 s (the 3rd run)
    assert stream.getvalue() == "43 of 100 runs done, 1 not passed, 43 %, ETA 1 min 54 s\n"


def test_durations_read_as_a_person_says_them():
    assert [duration(s) for s in (8.4, 59.6, 200, 3725)] == ["8 s", "1 min 00 s", "3 min 20 s", "1 h 02 min"]


def test_on_a_terminal_progress_is_a_tqdm_bar(clock):
    class Terminal(io.StringIO):
        def isatty(self):
            return True
    stream = Terminal()
    shown = Progress(200, lambda done, eta: "plain", stream=stream, unit="step", desc="run")
    shown.update(100, "t = 30 s of 60 s")
    shown.close()
    text = stream.getvalue()
    assert "run:  50%" in text and "100/200" in text and "t = 30 s of 60 s" in text and "plain" not in text
    assert text.endswith("\n")  # the messages after the bar start on their own line


def test_a_run_on_a_terminal_draws_the_bar_and_ends_its_line(tmp_path):
    """stderr a pseudo-terminal: the bar (carriage returns, the simulated time), then the run's message."""
    controller, terminal = pty.openpty()
    fcntl.ioctl(terminal, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))  # a terminal's 120 columns
    done = subprocess.run([COMMAND, "run", str(BUILD / "CoupledMasses.ssp"), "--stop-time", "2", "--out",
                           str(tmp_path)], stdout=subprocess.PIPE, stderr=terminal, timeout=120)
    os.close(terminal)
    chunks = []
    try:
        while chunk := os.read(controller, 65536):
            chunks.append(chunk)
    except OSError:  # the terminal's other end closed: all read
        pass
    os.close(controller)
    bar = b"".join(chunks).decode()
    assert done.returncode == 0
    assert "\r" in bar and "100%" in bar and "t = 2 s of 2 s" in bar, bar[-300:]
    assert done.stdout.decode().startswith("2001 rows x ")


def test_the_dask_dashboard_is_announced_where_bokeh_serves_it(monkeypatch, capsys):
    import importlib.util

    from hypersonic_cosim.campaign import engine

    class Client:
        dashboard_link = "http://127.0.0.1:40123/status"
    real = importlib.util.find_spec
    for installed in (False, True):
        monkeypatch.setattr(importlib.util, "find_spec",
                            lambda name, installed=installed: (real("json") if installed else None)
                            if name == "bokeh" else real(name))
        engine._dashboard(Client())
        assert capsys.readouterr().err == ("Dask dashboard: http://127.0.0.1:40123/status\n" if installed else "")
