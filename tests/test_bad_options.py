"""Every option of every command fed the bad values of its type: exit 2 and one line naming the option.

Table-driven: each command's options with their type (an integer count, a seed, a time, an address, a
folder, a description's names and sizes) and the values that type must refuse (not a number, nan, inf,
negative, zero, huge: beyond what the store holds or memory takes). Run through the real command line,
:func:`hypersonic_cosim.cli.main`, in process: an exit 70 (``internal error``), a hang, a traceback or a
second line fails the case. No FMU may be loaded for an option's refusal.
"""
import socket
import time
from pathlib import Path

import pytest

from cli_support import refused
from hypersonic_cosim.cli import main

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "build" / "HypersonicLoop.ssp"
MASSES = ROOT / "fmu_controller" / "descriptions" / "coupled_masses.toml"

INTEGER = ["x", "1.5", "nan", "inf", "-1", "0", str(2**64)]
TIME = ["x", "nan", "inf", "-inf", "-1", "0", "1e999"]

#: montecarlo: option -> its bad values
MONTECARLO = {
    "--runs": INTEGER + [str(2**31 + 1)],                         # a run's index is an int32 in traces.parquet
    "--seed": [v for v in INTEGER if v != "0"] + [str(2**63)],    # the seed is an int64 in runs.parquet
    "--workers": INTEGER + ["100000"],                            # -1 hung, 0 was accepted
    "--batch": INTEGER + ["1000000000"],
    "--trace-interval": TIME,                                     # nan was exit 70, -1 accepted
    "--stop-time": TIME,
    "--step": TIME,
    "--scheduler": ["x", "nan", "-1", "0", "tcp://", "tcp://host", "tcp://host:port", "tcp://host:0",
                    "tcp://host:99999", "http://host:8786", "tcp//host:8786"],
}
#: run: option -> (its bad values, the name its message uses)
RUN = {
    "--start-time": (["x", "nan", "inf", "-inf", "1e999"], "start time"),
    "--stop-time": (TIME, "stop time"),
    "--step": (TIME, "step"),
    "--output-interval": (TIME, "output interval"),
    "--run": (["x", "1.5", "nan", "-1", str(2**64)], "--run"),
}


def _montecarlo(tmp_path, *options):
    dispersions = tmp_path / "d.toml"
    dispersions.write_text('[[dispersion]]\nvariable = "plant.mass"\ndistribution = "uniform"\nlow = 9000.0\n'
                           'high = 9700.0\n')
    return ["montecarlo", SYSTEM, "--dispersions", dispersions, "--runs", "2", "--out", tmp_path / "c", *options]


CASES = [(option, value) for option, values in MONTECARLO.items() for value in values]


@pytest.mark.parametrize("option, value", CASES, ids=[f"{o}={v}" for o, v in CASES])
def test_montecarlo_refuses_every_bad_value_of_every_option(tmp_path, capsys, no_fmu_loaded, option, value):
    refused(_montecarlo(tmp_path, f"{option}={value}"), capsys, option)
    assert not (tmp_path / "c").exists()  # refused before anything was made


def test_montecarlo_takes_the_largest_values_the_store_holds(tmp_path, capsys, no_fmu_loaded, monkeypatch):
    import hypersonic_cosim.campaign.engine as engine
    taken = {}
    monkeypatch.setattr(engine, "run_campaign", lambda *args, **kwargs: taken.setdefault("args", args) and 1 / 0)
    code = main([str(a) for a in _montecarlo(tmp_path, "--runs", str(2**31), "--seed", str(2**63 - 1))])
    assert code == 70 and taken["args"][3:5] == (2**31, 2**63 - 1)  # passed on (the stand-in then fails)
    capsys.readouterr()


def test_an_unreachable_scheduler_is_refused_in_one_line_within_its_timeout(tmp_path, capsys, no_fmu_loaded):
    with socket.socket() as listener:  # a port nothing listens on: bound, then closed
        listener.bind(("127.0.0.1", 0))
        port = listener.getsockname()[1]
    started = time.monotonic()
    refused(_montecarlo(tmp_path, "--scheduler", f"tcp://127.0.0.1:{port}"), capsys, "--scheduler",
            "no scheduler answers there")
    assert time.monotonic() - started < 11 and not (tmp_path / "c").exists()


def test_an_out_that_is_a_file_or_cannot_be_made_is_refused_before_any_fmu(tmp_path, capsys, no_fmu_loaded):
    file = tmp_path / "file"
    file.write_text("x")
    for out in (file, file / "below"):
        argv = _montecarlo(tmp_path)
        argv[argv.index("--out") + 1] = out
        refused(argv, capsys, "--out", "cannot write a campaign there")


@pytest.mark.parametrize("text, expected", [
    ('{"runs": 3, "seed"', "damaged or cut"),
    ("", "damaged or cut"),
    ("[1, 2]", "not a JSON object"),
    ('{"runs": 3}', "holds a campaign with other settings"),
])
def test_a_cut_or_foreign_campaign_json_is_refused_in_one_line(tmp_path, capsys, text, expected):
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "campaign.json").write_text(text)
    refused(_montecarlo(tmp_path), capsys, "c", expected)


RUN_CASES = [(option, value, name) for option, (values, name) in RUN.items() for value in values]


@pytest.mark.parametrize("option, value, name", RUN_CASES, ids=[f"{o}={v}" for o, v, _ in RUN_CASES])
def test_run_refuses_every_bad_value_of_every_option(tmp_path, capsys, no_fmu_loaded, option, value, name):
    extra = ["--from-campaign", tmp_path] if option == "--run" else []
    if option == "--run":
        (tmp_path / "campaign.json").write_text("{}")
    err = refused(["run", SYSTEM, "--out", tmp_path / "out", f"{option}={value}", *extra], capsys)
    assert option in err or name in err, err  # argparse names the option, the library the quantity


@pytest.mark.parametrize("text, expected", [
    ('{"runs": 3, "se', "damaged or cut"),
    ("[]", "not a JSON object"),
    ('{"runs": "3"}', "not a campaign's settings"),
    (None, "no campaign there"),
])
def test_run_refuses_a_damaged_from_campaign_folder_in_one_line(tmp_path, capsys, no_fmu_loaded, text, expected):
    if text is not None:
        (tmp_path / "campaign.json").write_text(text)
    refused(["run", SYSTEM, "--from-campaign", tmp_path, "--run", "0", "--out", tmp_path / "out"], capsys,
            "--from-campaign", expected)


def _description(tmp_path, old, new):
    text = MASSES.read_text()
    assert old in text
    path = tmp_path / "d.toml"
    path.write_text(text.replace(old, new, 1))
    return path


#: export-controller: a change of coupled_masses.toml -> the key its refusal names
EXPORT = [
    ('name = "u1"', 'name = "e_q1"', "commands[1].name: 'e_q1' clashes"),       # the tracking error of q1
    ('name = "u1"', 'name = "q1_d"', "commands[1].name: 'q1_d' clashes"),       # the reference input of q1
    ('name = "u1"', 'name = "k_pd"', "commands[1].name: 'k_pd' clashes"),       # a design parameter
    ('name = "u1"', 'name = "limited"', "commands[1].name: 'limited' clashes"),  # a diagnostic output
    ('name = "u1"', 'name = "S_norm"', "commands[1].name: 'S_norm' clashes"),
    ('name = "q1_dot"', 'name = "u1"', "commands[1].name and network_inputs[2].name: 'u1' clashes"),
    ('name = "q1_dot"', 'name = "q2_d_dot"', "network_inputs[2].name: 'q2_d_dot' clashes"),
    ('model_name = "MassesController"', 'model_name = "class"', "model_name: 'class' is a Python keyword"),
    ('model_name = "MassesController"', 'model_name = "None"', "model_name: 'None' is a Python keyword"),
    ('model_name = "MassesController"', 'model_name = "match"', "model_name: 'match' is a Python keyword"),
    ('model_name = "MassesController"', 'model_name = "sys"', "model_name: 'sys' is a name"),
    ('model_name = "MassesController"', 'model_name = "DESCRIPTION"', "model_name: 'DESCRIPTION' is a name"),
    ('model_name = "MassesController"', 'model_name = "controller_slave"', "model_name: 'controller_slave'"),
    ('model_name = "MassesController"', 'model_name = "print"', "model_name: 'print' is a name"),
    ('model_name = "MassesController"', 'model_name = "1x"', "model_name: '1x' must be a name"),
    ('model_name = "MassesController"', 'model_name = ""', "model_name: '' must be a non-empty string"),
    ("relative_degree = 2", "relative_degree = 100000", "outputs[1].relative_degree: 100000 is above the limit 8"),
    ("relative_degree = 2", "relative_degree = 9", "outputs[1].relative_degree: 9 is above the limit 8"),
    ("relative_degree = 2", "relative_degree = 0", "outputs[1].relative_degree: 0 must be an integer >= 1"),
    ("relative_degree = 2", "relative_degree = -1", "outputs[1].relative_degree: -1 must be an integer >= 1"),
    ("relative_degree = 2", "relative_degree = 2.5", "outputs[1].relative_degree: 2.5 must be an integer"),
    ("relative_degree = 2", "relative_degree = nan", "outputs[1].relative_degree: nan must be an integer"),
    ("relative_degree = 2", 'relative_degree = "x"', "outputs[1].relative_degree: 'x' must be an integer"),
    ("relative_degree = 2", f"relative_degree = {2**64}", "outputs[1].relative_degree"),
]


@pytest.mark.parametrize("old, new, expected", EXPORT, ids=[new for _, new, _ in EXPORT])
def test_export_controller_refuses_names_and_sizes_it_cannot_build(tmp_path, capsys, old, new, expected):
    started = time.monotonic()
    script = ["--pythonfmu"] if old.startswith("model_name") else []  # the name binds the script's class
    refused(["export-controller", _description(tmp_path, old, new), "--out", tmp_path / "out", *script], capsys,
            expected)
    assert time.monotonic() - started < 5 and not list((tmp_path / "out").glob("*.fmu"))


def test_export_controller_refuses_an_out_it_cannot_write(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("x")
    refused(["export-controller", MASSES, "--out", file], capsys, "--out", "cannot write")
