"""Where a system's files come from: a .ssp archive, or a folder holding SystemStructure.ssd.

Every file an SSD names (FMUs, parameter sets) is resolved here, relative to
the archive's root or the SSD's folder. A name that would leave it (an absolute
path, a URI scheme, a ``..`` part) is refused, and so is an archive holding
such an entry (zip path traversal), before anything is read from it.

Archives are untrusted: an entry named twice, or whose declared size is a
compression bomb (:func:`check_entries`), refuses the archive before anything
is read; entries are then read with the declared size as a hard limit (zipfile
stops there and checks the CRC), documents into memory only below
:data:`MAX_DOCUMENT`, FMUs streamed to disk.
"""
import posixpath
import shutil
import zipfile
import zlib
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse

from .errors import SystemDescriptionError

SSD_NAME = "SystemStructure.ssd"
#: largest XML document (SSD, SSV, modelDescription.xml) read into memory [bytes]
MAX_DOCUMENT = 64 * 2**20
#: largest uncompressed size of one archive [bytes]: a limit on disk use, far above any FMU of this project
MAX_UNPACKED = 4 * 2**30
#: an entry this much larger than its compressed bytes, and above 16 MiB, is a compression bomb
MAX_RATIO, RATIO_FLOOR = 200, 16 * 2**20
#: what reading a damaged archive raises
ARCHIVE_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError)


def check_entries(archive, label):
    """Refuse an archive (a :class:`zipfile.ZipFile`) with duplicate entries or a compression bomb.

    Only the central directory is read: nothing is decompressed.
    """
    seen, total = set(), 0
    for info in archive.infolist():
        name = posixpath.normpath(info.filename)
        if name in seen:
            raise SystemDescriptionError(f"{label}: archive entry {info.filename!r} appears twice")
        seen.add(name)
        total += info.file_size
        if info.file_size > RATIO_FLOOR and info.file_size > MAX_RATIO * max(info.compress_size, 1):
            raise SystemDescriptionError(f"{label}: archive entry {info.filename!r} unpacks {info.compress_size} "
                                         f"bytes to {info.file_size}: a compression bomb, not read")
    if total > MAX_UNPACKED:
        raise SystemDescriptionError(f"{label}: the archive unpacks to {total} bytes, more than the "
                                     f"{MAX_UNPACKED} this master unpacks")


def _document_size(size, what):
    """Refuse an XML document of ``size`` bytes above :data:`MAX_DOCUMENT`; ``what`` names it."""
    if size > MAX_DOCUMENT:
        raise SystemDescriptionError(f"{what} is {size} bytes, more than the {MAX_DOCUMENT} read for an XML document")


def read_entry(archive, name, label):
    """The bytes of the archive's entry ``name`` (an XML document), refused above :data:`MAX_DOCUMENT`."""
    info = archive.getinfo(name)
    _document_size(info.file_size, f"{label}: archive entry {name!r}")
    try:
        return archive.read(info)
    except ARCHIVE_ERRORS as error:
        raise SystemDescriptionError(f"{label}: archive entry {name!r} cannot be read: {error}") from None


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
        if not self.archive and self.path.suffix.lower() == ".ssp":
            raise SystemDescriptionError(f"{self.path}: not a zip archive (damaged or truncated?): an .ssp is one")
        if self.archive:
            with self._open() as archive:
                self._entries = set()
                for entry in archive.namelist():
                    if _inside(entry) is None:
                        raise SystemDescriptionError(
                            f"{self.path}: archive entry {entry!r} escapes the archive (path traversal)")
                    self._entries.add(posixpath.normpath(entry))
                check_entries(archive, str(self.path))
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

    def _open(self):
        try:
            return zipfile.ZipFile(self.path)
        except ARCHIVE_ERRORS as error:
            raise SystemDescriptionError(f"{self.path}: not a readable archive: {error}") from None

    def exists(self, path):
        return path in self._entries if self.archive else (self.root / path).is_file()

    def read(self, path):
        """The bytes of the XML document ``path`` (already resolved)."""
        if self.archive:
            with self._open() as archive:
                return read_entry(archive, path, str(self.path))
        _document_size((self.root / path).stat().st_size, str(self.root / path))
        return (self.root / path).read_bytes()

    def read_ssd(self):
        return self.read(SSD_NAME) if self.archive else self.path.read_bytes()

    def copy_to(self, path, destination):
        """Copy the file ``path`` (already resolved) to the file ``destination``; returns it."""
        destination = Path(destination)
        if self.archive:
            try:
                with self._open() as archive, archive.open(path) as source, destination.open("wb") as out:
                    shutil.copyfileobj(source, out)
            except ARCHIVE_ERRORS as error:
                raise SystemDescriptionError(f"{self.path}: archive entry {path!r} cannot be read: {error}") from None
        else:
            shutil.copyfile(self.root / path, destination)
        return destination
