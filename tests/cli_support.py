"""Running the command line in process, for the tests of its refusals."""
from hypersonic_cosim.cli import main


def refused(argv, capsys, *expected):
    """Run the command line; assert exit 2 and one line of stderr holding every ``expected`` fragment."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("hypersonic-cosim: refused: "), err
    for fragment in expected:
        assert fragment in err, err
    return err
