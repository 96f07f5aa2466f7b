"""The README and the documentation site: short README, a strict mkdocs build, commands that parse, no stale sources."""
import argparse
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from hypersonic_cosim.builder import signal_tables
from hypersonic_cosim.cli import _parser

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = sorted((ROOT / "docs").rglob("*.md"))
QUICK_START = ("make demo", "make test")


def test_readme_is_short_and_keeps_the_quick_start():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; at most 200 (the rest belongs in docs/)"
    starts = [line.strip() for line in lines]
    for command in QUICK_START:
        assert any(s == command or s.startswith(command + " ") for s in starts), f"README.md: no {command!r} line"


def test_site_builds_strictly_without_warnings(tmp_path):
    mkdocs = Path(sys.executable).with_name("mkdocs")  # installed by make setup (the docs extra)
    environment = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    result = subprocess.run([str(mkdocs), "build", "--strict", "--config-file", str(ROOT / "mkdocs.yml"),
                             "--site-dir", str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True,
                            timeout=300, env=environment)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    assert "WARNING" not in output, output
    assert (tmp_path / "site" / "fmus" / "plant" / "index.html").is_file()


def test_committed_signal_tables_are_generated_from_the_variable_tables():
    files = signal_tables.generated_files()
    assert len(files) == 5
    for path, text in files.items():
        assert path.is_file(), f"{path.name} missing: python -m hypersonic_cosim.builder.signal_tables"
        assert path.read_text(encoding="utf-8") == text, (
            f"{path.name} is stale: python -m hypersonic_cosim.builder.signal_tables")


def test_a_signal_table_has_every_variable_with_its_unit():
    from hypersonic_cosim.fmu_plant.variables import VARIABLES
    text = signal_tables.signal_table("HypersonicPlant.fmu", VARIABLES)
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == len(VARIABLES)
    assert "| `V` | output | ft/s |  | >= 0.0 |" in text
    assert "| `mass` | parameter | slug | 9375.0 | >= 0.0 |" in text


def _code_lines(path):
    """The lines of a Markdown file's code blocks (indented or fenced), continuation lines joined."""
    fenced, block = False, []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced or line.startswith("    "):
            block.append(line.strip())
    joined = []
    for line in block:
        if joined and joined[-1].endswith("\\"):
            joined[-1] = joined[-1][:-1] + " " + line
        else:
            joined.append(line)
    return joined


def _command_lines():
    """(where, command line) of every hypersonic-cosim command in a code block of README.md and docs/."""
    found = []
    for path in [README, *PAGES]:
        for line in _code_lines(path):
            # a command ends at the line's end or where a shell construct around it does ("$(...)")
            # (the program's name, not a word of an XML example: org.hypersonic-cosim, urn:hypersonic-cosim:...)
            match = re.search(r"(?:^|(?<=[\s(|;&]))(?:\.venv/bin/)?hypersonic-cosim(?=\s|$)(?:\s[^\"`)]*)?", line)
            if match:
                found.append((f"{path.relative_to(ROOT)}: {line}", match.group(0).strip()))
    return found


COMMANDS = _command_lines()


def test_the_documentation_shows_commands():
    assert len(COMMANDS) >= 15, COMMANDS


def _subcommands(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


@pytest.mark.parametrize("where, line", COMMANDS, ids=[w for w, _ in COMMANDS])
def test_every_documented_command_parses(where, line):
    parser = _parser()
    words = shlex.split(line, comments=True)[1:]
    first = words[0] if words else ""
    known = set(_subcommands(parser)) | {o for a in parser._actions for o in a.option_strings}
    assert first in known, (f"{where}: the parser has no {first!r} (it has: {', '.join(sorted(known))}); "
                            "the documentation names a command that does not exist")
    try:
        parser.parse_args(words)
    except SystemExit as stop:  # --version and --help exit 0; a refusal exits 2 after printing the reason
        assert stop.code == 0, f"{where}: the parser refuses it (exit {stop.code})"


def test_no_file_cites_the_unshipped_sources():
    """The method, plant and differentiator notes are docs pages; nothing may point at files we do not ship."""
    needle = "shared" + "/"
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.splitlines()
    citing = []
    for name in listed:
        path = ROOT / name
        if not path.is_file() or path.suffix in (".png", ".fmu", ".ssp", ".so", ".parquet", ".arrows"):
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        citing += [f"{name}:{k}" for k, line in enumerate(text.splitlines(), 1) if needle in line]
    assert not citing, citing
