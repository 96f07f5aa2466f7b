"""The command line starts light (issue 25): --help, --version and the parser import no heavy module, and a
one-step run imports only what running needs (no scipy, dask, matplotlib)."""
import subprocess
import sys
from pathlib import Path

import hypersonic_cosim

ROOT = Path(__file__).resolve().parents[1]
COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
HEAVY = ("numpy", "scipy", "pyarrow", "dask", "distributed", "matplotlib", "fmpy", "lxml", "tqdm")


def _imported_after(code):
    """The top-level packages of HEAVY in sys.modules after ``code`` ran in a fresh interpreter."""
    probe = f"{code}\nimport sys\nprint(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def test_building_the_parser_imports_no_heavy_module():
    assert _imported_after("from hypersonic_cosim.cli import _parser\n_parser()") == set()


def test_help_imports_no_heavy_module():
    """-X importtime lists every module the interpreter imported, on stderr, whatever the code's own exit."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "hypersonic_cosim.cli", "--help"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0 and "montecarlo" in done.stdout and "info" in done.stdout
    imported = {line.split("|")[-1].strip().split(".")[0] for line in done.stderr.splitlines()
                if line.startswith("import time:")}
    assert "hypersonic_cosim" in imported  # the probe sees our own imports: it can fail
    assert imported & set(HEAVY) == set(), imported & set(HEAVY)


def test_a_one_step_run_imports_no_scipy_dask_or_matplotlib(tmp_path):
    code = (f"from hypersonic_cosim.cli import main\n"
            f"assert main(['run', {str(ROOT / 'build' / 'HypersonicLoop.ssp')!r}, '--stop-time', '0.001', "
            f"'--out', {str(tmp_path)!r}]) == 0")
    imported = _imported_after(code)
    assert {"numpy", "fmpy"} <= imported  # what a run needs, loaded when it ran
    assert imported & {"scipy", "dask", "distributed", "matplotlib"} == set()
    assert (tmp_path / "results.arrows").is_file()


def test_the_clopper_pearson_bound_imports_scipy_only_when_computed():
    assert "scipy" not in _imported_after("import hypersonic_cosim.campaign.summary")
    assert "scipy" in _imported_after("from hypersonic_cosim.campaign.summary import clopper_pearson_lower\n"
                                      "clopper_pearson_lower(3, 4)")


def test_version_prints_the_packages_version():
    done = subprocess.run([COMMAND, "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout == f"hypersonic-cosim {hypersonic_cosim.__version__}\n"
    assert hypersonic_cosim.__version__ == "0.2.0"
