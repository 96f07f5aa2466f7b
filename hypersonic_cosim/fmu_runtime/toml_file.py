"""Reading a TOML file (standard library) with every failure as one line naming the file.

tomllib is imported when a file is read: an FMU whose description is embedded parsed (the exported
controllers) imports this module and never reads one."""
from pathlib import Path


def read_toml(path, error):
    """The parsed TOML of ``path``; raises ``error`` (an exception class) with the file and the reason."""
    import tomllib
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as failure:
        raise error(f"{path}: cannot be read: {failure.strerror or failure}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as failure:
        raise error(f"{path}: not valid TOML: {failure}") from None
