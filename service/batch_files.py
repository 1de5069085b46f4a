"""The files of a batch upload: repeated ``file`` parts, or one zip of them, within limits.

The parts arrive spooled to disk by the multipart parser; a :class:`BatchFile`
reads its bytes only when they are kept (:meth:`BatchFile.load`), so a batch
holds in memory no more files at once than are being read.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import PurePosixPath
from typing import BinaryIO

from model import MeasurementError

__all__ = ["MAX_BATCH_FILES", "BatchFile", "expanded"]

#: Most files in one batch.
MAX_BATCH_FILES = 2000


@dataclass(frozen=True)
class BatchFile:
    """One measurement file of a batch: its name as sent (a zip member's path), its media
    type, and how to read its bytes."""

    name: str
    media_type: str
    load: Callable[[], bytes]


def _whole(stream: BinaryIO) -> Callable[[], bytes]:
    def load() -> bytes:
        stream.seek(0)
        return stream.read()

    return load


def _is_zip(name: str, stream: BinaryIO) -> bool:
    stream.seek(0)
    head = stream.read(4)
    stream.seek(0)
    return name.lower().endswith(".zip") or head == b"PK\x03\x04"


def _member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, zip_name: str) -> BatchFile:
    def load() -> bytes:
        try:
            return archive.read(info)
        except (zipfile.BadZipFile, NotImplementedError, RuntimeError, ValueError) as exc:
            raise MeasurementError(f"cannot unpack {info.filename}: {exc}", file=zip_name) from None

    return BatchFile(info.filename, "application/octet-stream", load)


def _members(name: str, stream: BinaryIO, max_bytes: int) -> list[BatchFile]:
    try:
        archive = zipfile.ZipFile(stream)
    except (zipfile.BadZipFile, ValueError) as exc:
        raise MeasurementError(f"not a zip file that can be read: {exc}", file=name) from None
    infos = archive.infolist()
    if len(infos) > 2 * MAX_BATCH_FILES:
        raise MeasurementError(f"{len(infos)} entries; a batch holds at most {MAX_BATCH_FILES} "
                               "files", file=name)  # fmt: skip
    infos = [i for i in infos if not i.is_dir()
             and not any(p.startswith(".") for p in PurePosixPath(i.filename).parts)]  # fmt: skip
    if sum(i.file_size for i in infos) > max_bytes:
        raise MeasurementError(
            f"unpacks to more than AIRSPRING_MAX_BATCH_BYTES ({max_bytes} bytes)", file=name
        )
    return [_member(archive, i, name) for i in infos]


def expanded(parts: list[tuple[str, str, BinaryIO]], max_bytes: int) -> list[BatchFile]:
    """The measurement files of an upload's parts (name, media type, spooled file): a
    single zip unpacked (hidden files and folders left out), anything else as sent.

    Raises
    ------
    MeasurementError
        Naming the file: a zip that cannot be read or unpacks past ``max_bytes``,
        no files, more than :data:`MAX_BATCH_FILES`, or a name given twice.
    """
    if len(parts) == 1 and _is_zip(parts[0][0], parts[0][2]):
        files = _members(parts[0][0], parts[0][2], max_bytes)
    else:
        files = [BatchFile(name, media, _whole(stream)) for name, media, stream in parts]
    if not files:
        raise MeasurementError("the batch holds no file: send repeated file parts or one zip")
    if len(files) > MAX_BATCH_FILES:
        raise MeasurementError(f"{len(files)} files; a batch holds at most {MAX_BATCH_FILES}")
    names = [f.name for f in files]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MeasurementError("sent twice: give each file a name of its own", file=twice[0])
    return files
