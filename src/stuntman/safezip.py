"""Reading zip files from elsewhere with bounded memory (bundles, skops model files).

``read_members(path, ...)`` returns every member's bytes, read in chunks of ``CHUNK_BYTES`` and counted as
they are decompressed: a member whose header understates its size, a zip bomb, a member over
``max_member_bytes`` or an archive over ``max_total_bytes`` stops at the limit instead of allocating
gigabytes (``zipfile.ZipFile.read`` asks the decompressor for up to 2 GiB at once). CRC errors, truncated
or encrypted members and unsupported compression become ``ZipLimitError`` with one line, never a
traceback. ``rebuild(members)`` writes the verified bytes into a fresh, uncompressed in-memory zip, so a
library that reads the archive again (skops) sees only what was checked.
"""

from __future__ import annotations

import io
import zipfile
import zlib
from pathlib import Path

CHUNK_BYTES = 1 << 20  # decompress at most this much at a time
MAX_MEMBERS = 10_000  # a skops file holds one member per array: a few dozen for stuntman's models


class ZipLimitError(ValueError):
    """The archive is not a readable zip, or is larger than the limits allow."""


def read_members(path: str | Path | io.BytesIO, max_member_bytes: int, max_total_bytes: int,
                 what: str = "archive") -> dict[str, bytes]:
    """All members of the zip at ``path`` as bytes, each verified against its CRC; raises ZipLimitError."""
    label = what if isinstance(path, io.BytesIO) else f"{path}"
    try:
        z = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError) as e:
        raise ZipLimitError(f"{label} is not a readable zip file ({type(e).__name__})") from None
    out: dict[str, bytes] = {}
    total = 0
    with z:
        infos = z.infolist()
        if len(infos) > MAX_MEMBERS:
            raise ZipLimitError(f"{label} has {len(infos)} members (limit {MAX_MEMBERS}); refused")
        for info in infos:
            name = info.filename
            if name in out:
                raise ZipLimitError(f"{label} holds the member {name!r} twice; refused")
            if info.file_size > max_member_bytes:
                raise ZipLimitError(f"{label}: member {name!r} is {info.file_size} bytes (limit "
                                    f"{max_member_bytes}); refused")
            buf = io.BytesIO()
            try:
                with z.open(info) as fh:
                    while True:
                        chunk = fh.read(CHUNK_BYTES)
                        if not chunk:
                            break
                        buf.write(chunk)
                        total += len(chunk)
                        if buf.tell() > max_member_bytes or total > max_total_bytes:
                            raise ZipLimitError(f"{label}: member {name!r} decompresses past the size limit "
                                                f"({max_member_bytes} bytes per member, {max_total_bytes} in all); "
                                                "refused")
            except ZipLimitError:
                raise
            except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError,
                    ValueError) as e:
                msg = str(e).splitlines()[0] if str(e) else type(e).__name__
                raise ZipLimitError(f"{label}: member {name!r} is damaged ({msg}); refused") from None
            out[name] = buf.getvalue()
    return out


def rebuild(members: dict[str, bytes]) -> bytes:
    """A fresh uncompressed zip holding exactly ``members``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buf.getvalue()
