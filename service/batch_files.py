"""The files of a batch upload: repeated ``file`` parts, or one zip of them, within limits."""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import PurePosixPath

from model import MeasurementError

__all__ = ["MAX_BATCH_FILES", "BatchFile", "expanded"]

#: Most files in one batch.
MAX_BATCH_FILES = 2000


@dataclass(frozen=True)
class BatchFile:
    """One measurement file of a batch: its name as sent (a zip member's path) and bytes."""

    name: str
    content: bytes
    media_type: str


def _is_zip(name: str, content: bytes) -> bool:
    return name.lower().endswith(".zip") or content[:4] == b"PK\x03\x04"


def _members(name: str, content: bytes, max_bytes: int) -> list[BatchFile]:
    try:
        archive = zipfile.ZipFile(io.BytesIO(content))
    except zipfile.BadZipFile as exc:
        raise MeasurementError(f"not a zip file that can be read: {exc}", file=name) from None
    with archive:
        infos = [i for i in archive.infolist() if not i.is_dir()]
        infos = [i for i in infos if not PurePosixPath(i.filename).name.startswith(".")]
        if sum(i.file_size for i in infos) > max_bytes:
            raise MeasurementError(
                f"unpacks to more than AIRSPRING_MAX_BATCH_BYTES ({max_bytes} bytes)", file=name
            )
        return [BatchFile(i.filename, archive.read(i), "application/octet-stream") for i in infos]


def expanded(files: list[BatchFile], max_bytes: int) -> list[BatchFile]:
    """The measurement files of an upload: a single zip unpacked (hidden files and
    folders left out), anything else as sent.

    Raises
    ------
    MeasurementError
        Naming the file: a zip that cannot be read or unpacks past ``max_bytes``,
        no files, more than :data:`MAX_BATCH_FILES`, or a name given twice.
    """
    if len(files) == 1 and _is_zip(files[0].name, files[0].content):
        files = _members(files[0].name, files[0].content, max_bytes)
    if not files:
        raise MeasurementError("the batch holds no file: send repeated file parts or one zip")
    if len(files) > MAX_BATCH_FILES:
        raise MeasurementError(f"{len(files)} files; a batch holds at most {MAX_BATCH_FILES}")
    names = [f.name for f in files]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MeasurementError("sent twice: give each file a name of its own", file=twice[0])
    return files
