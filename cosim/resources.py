"""Where a system's files come from: a .ssp archive, or a folder holding SystemStructure.ssd.

Every file an SSD names (FMUs, parameter sets) is resolved here, relative to
the archive's root or the SSD's folder. A name that would leave it (an absolute
path, a URI scheme, a ``..`` part) is refused, and so is an archive holding
such an entry (zip path traversal), before anything is read from it.
"""
import posixpath
import shutil
import zipfile
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse

from .errors import SystemDescriptionError

SSD_NAME = "SystemStructure.ssd"


def _inside(name):
    """``name`` as a normalised relative POSIX path, or None if it escapes the root."""
    if "\\" in name or urlparse(name).scheme or name.startswith("/"):
        return None
    path = posixpath.normpath(unquote(name))
    if path.startswith("../") or path == ".." or PurePosixPath(path).is_absolute():
        return None
    return path


class SystemSource:
    """The files of one system; ``label`` is how messages name the SSD."""

    def __init__(self, path):
        self.path = Path(path)
        if self.path.is_dir():
            self.path = self.path / SSD_NAME
        if not self.path.exists():
            raise SystemDescriptionError(f"{self.path}: no such file")
        self.archive = zipfile.is_zipfile(self.path)
        if self.archive:
            with zipfile.ZipFile(self.path) as archive:
                self._entries = set()
                for entry in archive.namelist():
                    if _inside(entry) is None:
                        raise SystemDescriptionError(
                            f"{self.path}: archive entry {entry!r} escapes the archive (path traversal)")
                    self._entries.add(posixpath.normpath(entry))
            if SSD_NAME not in self._entries:
                raise SystemDescriptionError(f"{self.path}: the archive has no {SSD_NAME} at its root")
            self.label = f"{self.path.name}/{SSD_NAME}"
        else:
            self.root = self.path.parent
            self.label = str(self.path)

    def resolve(self, name, where):
        """The normalised relative name of ``name``; ``where`` (file:line and element) names the referrer."""
        path = _inside(name)
        if path is None:
            raise SystemDescriptionError(f"{where}: source {name!r} escapes the system's folder or archive")
        if not self.exists(path):
            raise SystemDescriptionError(f"{where}: source {name!r} does not exist")
        return path

    def exists(self, path):
        return path in self._entries if self.archive else (self.root / path).is_file()

    def read(self, path):
        if self.archive:
            with zipfile.ZipFile(self.path) as archive:
                return archive.read(path)
        return (self.root / path).read_bytes()

    def read_ssd(self):
        return self.read(SSD_NAME) if self.archive else self.path.read_bytes()

    def copy_to(self, path, destination):
        """Copy the file ``path`` (already resolved) to the file ``destination``; returns it."""
        destination = Path(destination)
        if self.archive:
            with zipfile.ZipFile(self.path) as archive, archive.open(path) as source, destination.open("wb") as out:
                shutil.copyfileobj(source, out)
        else:
            shutil.copyfile(self.root / path, destination)
        return destination
