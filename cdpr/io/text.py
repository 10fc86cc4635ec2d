"""Decoding of the text files cdpr reads: UTF-8 with an optional byte-order mark, typed errors.

Model files (TOML), experiment files (CSV), CASPR XML and WireX ``.wcrfx`` files are text. A
file saved by a spreadsheet or a Windows editor often starts with a UTF-8 byte-order mark
(``EF BB BF``) or is in another encoding (UTF-16, Latin-1). :func:`decode` accepts the mark
anywhere cdpr reads text and reports any other encoding as a typed error naming the file, the
byte offset of the first byte that is not UTF-8 and the expected encoding, instead of a bare
:class:`UnicodeDecodeError`. :func:`check_xml` does the same for XML bytes that declare (or
default to) UTF-8, before the XML parser sees them.
"""

from __future__ import annotations

import codecs
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

from cdpr.errors import InvalidInputError

__all__ = ["BOM", "check_xml", "decode", "parse_xml", "read_text"]

#: The UTF-8 byte-order mark.
BOM = codecs.BOM_UTF8
_UTF16 = {codecs.BOM_UTF32_LE: "UTF-32 LE", codecs.BOM_UTF32_BE: "UTF-32 BE",
          codecs.BOM_UTF16_LE: "UTF-16 LE", codecs.BOM_UTF16_BE: "UTF-16 BE"}  # longest first
_DECLARED = re.compile(rb"""^<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")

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


def check_xml(data: bytes, source: str, error: ErrorFactory = InvalidInputError,
              what: str = "an XML file") -> bytes:
    """XML bytes checked to be UTF-8 when they declare UTF-8 or nothing (XML's default).

    A UTF-8 byte-order mark is kept (the XML parser accepts it); a file declaring another
    encoding (``<?xml ... encoding="iso-8859-1"?>``) or starting with a UTF-16 mark is left to
    the parser.

    Raises
    ------
    InvalidInputError
        (of the type ``error`` makes) naming the byte offset of the first byte that is not
        UTF-8.
    """
    if any(data.startswith(m) for m in _UTF16):
        return data
    body = data[len(BOM):] if data.startswith(BOM) else data
    declared = _DECLARED.match(body.lstrip())
    if declared is None or declared.group(1).lower().replace(b"_", b"-") in (b"utf-8", b"utf8"):
        decode(body, source, error, what)
    return data


def parse_xml(source: str | Path, name: str, what: str,
              error: ErrorFactory = InvalidInputError) -> ET.Element:
    """The root of an XML file (a path) or text (starting with ``<``, a byte-order mark allowed).

    A file declaring UTF-8 or no encoding is checked to be UTF-8 first (:func:`check_xml`).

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
        if stripped.startswith("<"):
            return ET.fromstring(stripped)
        try:
            data = Path(text).read_bytes()
        except OSError as err:
            raise error(name, text[:80], f"{what} that can be read ({err.strerror or err})") from None
        check_xml(data, text, lambda src, v, exp: error(f"{name} ({src})", v, exp), what)
        return ET.fromstring(data)
    except ET.ParseError as err:
        raise error(name, text[:80], f"{what}, well-formed ({err})") from None
