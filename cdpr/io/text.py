"""Decoding of the text files cdpr reads: UTF-8 with an optional byte-order mark, typed errors.

Model files (TOML), experiment files (CSV), CASPR XML and WireX ``.wcrfx`` files are text. A
file saved by a spreadsheet or a Windows editor often starts with a UTF-8 byte-order mark
(``EF BB BF``) or is in another encoding (UTF-16, Latin-1). :func:`decode` accepts the mark
anywhere cdpr reads text and reports any other encoding as a typed error naming the file, the
byte offset of the first byte that is not UTF-8 and the expected encoding, instead of a bare
:class:`UnicodeDecodeError`. :func:`decode_xml` decodes XML bytes by the XML rules (mark,
first bytes, declaration) before the XML parser sees them.
"""

from __future__ import annotations

import codecs
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

from cdpr.errors import InvalidInputError

__all__ = ["BOM", "decode", "decode_xml", "parse_xml", "read_text"]

#: The UTF-8 byte-order mark.
BOM = codecs.BOM_UTF8
_UTF16 = {codecs.BOM_UTF32_LE: "UTF-32 LE", codecs.BOM_UTF32_BE: "UTF-32 BE",
          codecs.BOM_UTF16_LE: "UTF-16 LE", codecs.BOM_UTF16_BE: "UTF-16 BE"}  # longest first
_DECLARED = re.compile(rb"""^<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")
_DECLARATION = re.compile(r"""^(\s*<\?xml[^>]*?)\s+encoding\s*=\s*["'][^"']*["']""")

#: ``error(source, value, expected)`` builds the typed error of one kind of file.
ErrorFactory = Callable[[str, object, str], InvalidInputError]


def decode(data: bytes, source: str, error: ErrorFactory = InvalidInputError,
           what: str = "a text file") -> str:
    """``data`` decoded as UTF-8, a leading byte-order mark dropped.

    Parameters
    ----------
    data
        The file's bytes.
    source
        The file's name (for the message).
    error
        The typed error to raise, called as ``error(source, value, expected)``.
    what
        What the file is, with its article ("a model file (TOML)", "an experiment file (CSV)").

    Raises
    ------
    InvalidInputError
        (of the type ``error`` makes) if ``data`` is not UTF-8: names the byte offset, the
        offending bytes and the expected encoding.
    """
    for mark, name in _UTF16.items():
        if data.startswith(mark):
            raise error(source, f"a {name} byte-order mark at byte offset 0",
                        f"{what} encoded as UTF-8 (this one is {name}: save it as UTF-8)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        bad = data[err.start:err.end]
        line = data.count(b"\n", 0, err.start) + 1
        raise error(source, f"byte(s) {bad.hex(' ')} at byte offset {err.start} (line {line})",
                    f"{what} encoded as UTF-8 ({err.reason}; save it as UTF-8, with or"
                    " without a byte-order mark)") from None


def read_text(path: str | Path, error: ErrorFactory = InvalidInputError,
              what: str = "a text file") -> str:
    """The text of the file ``path`` (UTF-8, optional byte-order mark), see :func:`decode`.

    Raises
    ------
    InvalidInputError
        (of the type ``error`` makes) if the file cannot be read or is not UTF-8.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise error(str(path), str(path), f"{what} that can be read ({err.strerror or err})") from None
    return decode(data, str(path), error, what)


_SNIFF = ((codecs.BOM_UTF32_LE, "utf-32"), (codecs.BOM_UTF32_BE, "utf-32"),
          (BOM, "utf-8-sig"), (codecs.BOM_UTF16_LE, "utf-16"), (codecs.BOM_UTF16_BE, "utf-16"),
          (b"\x00\x00\x00<", "utf-32-be"), (b"<\x00\x00\x00", "utf-32-le"),
          (b"\x00<\x00?", "utf-16-be"), (b"<\x00?\x00", "utf-16-le"))


def decode_xml(data: bytes, source: str, error: ErrorFactory = InvalidInputError,
               what: str = "an XML file") -> str:
    """XML bytes decoded to text as the XML rules say, the encoding declaration removed.

    The encoding is the byte-order mark's (UTF-8, UTF-16, UTF-32), else the one the first bytes
    show (XML 1.0 appendix F: UTF-16/32 without a mark), else the declared one
    (``<?xml ... encoding="iso-8859-1"?>``), else UTF-8. Decoding is Python's, so every codec
    Python knows is read, and a byte that does not fit is a typed error with its offset.

    Raises
    ------
    InvalidInputError
        (of the type ``error`` makes) naming the byte offset of the first byte that does not
        decode, or an unknown declared encoding.
    """
    codec = next((c for mark, c in _SNIFF if data.startswith(mark)), None)
    if codec is None:
        declared = _DECLARED.match(data.lstrip())
        codec = declared.group(1).decode("ascii") if declared else "utf-8"
    try:
        codecs.lookup(codec)
    except LookupError:
        raise error(source, f"encoding={codec!r}", f"{what} in an encoding Python knows (UTF-8"
                    " is best)") from None
    if codec.lower().replace("_", "-") in ("utf-8", "utf8"):
        text = decode(data, source, error, what)  # the same message as every UTF-8 file
    else:
        try:
            text = data.decode(codec)
        except UnicodeDecodeError as err:
            raise error(source, f"byte(s) {data[err.start:err.end].hex(' ')} at byte offset"
                        f" {err.start}", f"{what} in its declared or marked encoding {codec}"
                        f" ({err.reason}; save it as UTF-8)") from None
    text = text.lstrip("\ufeff")
    return _DECLARATION.sub(r"\1", text, count=1)  # str input: the parser must not re-decode


def parse_xml(source: str | Path, name: str, what: str,
              error: ErrorFactory = InvalidInputError) -> ET.Element:
    """The root of an XML file (a path) or text (starting with ``<``, a byte-order mark allowed).

    A file is decoded by :func:`decode_xml` (its mark, its first bytes, its declaration, else
    UTF-8).

    Parameters
    ----------
    source
        A path, or the XML text itself.
    name
        The argument's name in errors (``"bodies"``, ``"wcrfx"``).
    what
        What the file is, with its article ("a CASPR bodies XML file").
    error
        The typed error to raise, called as ``error(name, value, expected)``.

    Raises
    ------
    InvalidInputError
        (of the type ``error`` makes) if the file cannot be read, is not UTF-8 (naming the byte
        offset) or is not well-formed XML.
    """
    text = source if isinstance(source, str) else str(source)
    stripped = text.lstrip("\ufeff \t\r\n")
    try:
        if stripped.startswith("<"):  # text: already decoded, its declaration is moot
            return ET.fromstring(_DECLARATION.sub(r"\1", stripped, count=1))
        try:
            data = Path(text).read_bytes()
        except OSError as err:
            raise error(name, text[:80], f"{what} that can be read ({err.strerror or err})") from None
        return ET.fromstring(decode_xml(
            data, text, lambda src, v, exp: error(f"{name} ({src})", v, exp), what))
    except ET.ParseError as err:
        raise error(name, text[:80], f"{what}, well-formed ({err})") from None
