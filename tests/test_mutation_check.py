"""tools/mutation_check.py fails on a stale mutant (its snippet no longer in its file), before any run."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("mutation_check", ROOT / "tools" / "mutation_check.py")
mutation_check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mutation_check)


def test_every_mutant_is_current():
    assert [m.what for m in mutation_check.MUTANTS if mutation_check._stale(m)] == []


def test_a_stale_mutant_fails_the_check_and_the_listing_naming_it(monkeypatch, capsys):
    stale = mutation_check.Mutant("a rewritten snippet", "hypersonic_cosim/master/schedule.py",
                                  "this text is not in schedule.py", "x", ("tests/test_off_nominal_paths.py",))
    monkeypatch.setattr(mutation_check, "MUTANTS", mutation_check.MUTANTS[:1] + (stale,))
    monkeypatch.setattr(mutation_check, "_run", lambda mutant: (_ for _ in ()).throw(AssertionError("ran")))
    assert mutation_check.main(["--list"]) == 1
    listed = capsys.readouterr()
    assert " 2. a rewritten snippet" in listed.out and "[stale: its snippet occurs 0 times" in listed.out
    assert mutation_check.main([]) == 1  # nothing run (_run would raise)
    err = capsys.readouterr().err
    assert " 2. stale: its snippet occurs 0 times in hypersonic_cosim/master/schedule.py" in err
    assert "1 stale mutant(s)" in err
    assert mutation_check.main(["1", "--list"]) == 0  # the current one alone: listed, not stale
