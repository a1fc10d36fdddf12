"""From a path to text: file checks, a size cap, and the encoding of rheometer exports.

Rheometer software writes UTF-16 (Anton Paar RheoCompass, with a byte-order mark),
UTF-8 with or without a BOM (Excel's "CSV UTF-8"), or a Windows code page (German
umlauts in cp1252 / latin-1). The encoding is found by explicit rules, in this order:
a BOM; the pattern of NUL bytes of UTF-16 text without a BOM; strict UTF-8; cp1252;
latin-1. Bytes that are none of these (NUL bytes out of the UTF-16 pattern, control
characters, a known binary signature) are refused as a binary file.
"""
from __future__ import annotations

import codecs
import hashlib
import os

from alys.core.errors import InputError
from alys.core.io import read_bytes

__all__ = ["MAX_FILE_BYTES", "read_text", "decode"]

#: Largest file :func:`read_text` reads (200 MiB), about 5e6 rows of a two-column table.
MAX_FILE_BYTES = 200 * 2 ** 20

# UTF-32 before UTF-16: the UTF-32-LE mark starts with the UTF-16-LE one
_BOMS = ((codecs.BOM_UTF32_LE, "utf-32-le"), (codecs.BOM_UTF32_BE, "utf-32-be"),
         (codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"),
         (codecs.BOM_UTF16_BE, "utf-16-be"))
_SIGNATURES = ((b"PK\x03\x04", "a ZIP archive (an .xlsx workbook?)"),
               (b"\xd0\xcf\x11\xe0", "an OLE2 container (an .xls workbook?)"),
               (b"%PDF", "a PDF document"), (b"\x89PNG", "a PNG image"),
               (b"\x1f\x8b", "a gzip archive"), (b"SQLite format 3", "an SQLite database"))
_TEXT_CONTROLS = frozenset("\t\n\r\f\v")
_SAMPLE = 65536


def read_text(path, max_bytes=MAX_FILE_BYTES):
    """Read and decode a text file, refusing what is not a readable text file.

    Parameters
    ----------
    path : str or path-like
    max_bytes : int
        Largest size read; a bigger file raises (the cap is named in the message).

    Returns
    -------
    text : str
        The decoded text, line ends normalised to ``\\n``.
    encoding : str
        The codec used, with ``'-bom'`` appended when a byte-order mark was found.
    sha256 : str
        Hex digest of the file's bytes, for provenance.

    Raises
    ------
    InputError
        ``FILE: problem`` for a missing file, a directory or other non-regular file, an
        unreadable file, an empty file, a file over ``max_bytes`` or a binary file.
    """
    where = os.fspath(path)
    data = read_bytes(where, max_bytes, "data file")
    if not data:
        raise InputError(f"{where}: empty file (0 bytes)")
    text, encoding = decode(data, where)
    return text, encoding, hashlib.sha256(data).hexdigest()


def decode(data, where="<bytes>"):
    """Decode the bytes of a text file by the rules of the module docstring.

    Parameters
    ----------
    data : bytes
    where : str
        Name used in messages.

    Returns
    -------
    text : str
        Line ends normalised to ``\\n``, a leading BOM removed.
    encoding : str
        ``'utf-16-le-bom'``, ``'utf-16-le'`` (by the NUL pattern), ``'utf-8'``,
        ``'cp1252'``, ``'latin-1'``, ...

    Raises
    ------
    InputError
        Binary data, or text that is not valid in the encoding its BOM announces.
    """
    for bom, codec in _BOMS:
        if data.startswith(bom):
            return _finish(_strict(data[len(bom):], codec, where), where), codec + "-bom"
    codec = _utf16_by_nuls(data[:_SAMPLE])
    if codec is not None:
        return _finish(_strict(data, codec, where), where), codec
    if b"\x00" in data:
        _binary(where, data, "NUL bytes")
    for codec in ("utf-8", "cp1252"):
        try:
            return _finish(data.decode(codec), where), codec
        except UnicodeDecodeError:
            pass
    return _finish(data.decode("latin-1"), where), "latin-1"


def _utf16_by_nuls(sample):
    """'utf-16-le'/'utf-16-be' when NULs sit on one parity (ASCII text in UTF-16), else None."""
    half = len(sample) // 2
    if half < 2 or b"\x00" not in sample:
        return None
    even, odd = sample[0::2].count(0), sample[1::2].count(0)
    if odd >= 0.3 * half and even <= 0.02 * half:
        return "utf-16-le"
    if even >= 0.3 * half and odd <= 0.02 * half:
        return "utf-16-be"
    return None


def _strict(data, codec, where):
    if codec.startswith(("utf-16", "utf-32")) and len(data) % (2 if "16" in codec else 4):
        data = data[:-(len(data) % (2 if "16" in codec else 4))]   # a truncated last char
    try:
        return data.decode(codec)
    except UnicodeDecodeError as err:
        raise InputError(f"{where}: not valid {codec.upper()} text (byte {err.start}: "
                         f"{err.reason})") from None


def _finish(text, where):
    sample = text[:_SAMPLE]
    controls = sum(1 for c in sample if c < " " and c not in _TEXT_CONTROLS)
    if "\x00" in sample or controls > 0.01 * len(sample):
        _binary(where, sample.encode("utf-8", "replace"), "control characters")
    if text.startswith("\ufeff"):
        text = text[1:]
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _binary(where, data, what):
    kind = next((name for sig, name in _SIGNATURES if data.startswith(sig)), None)
    raise InputError(f"{where}: binary file, not text ({kind or what}); export the "
                     "flow curve as CSV or text")
