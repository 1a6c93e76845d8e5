"""Student text made safe for every output: terminal text, JSON, Gradescope, HTML and CSV.

Everything a submission controls — its file and folder names, exception messages, what it
printed or returned — reaches the reports. Here it is made harmless once per output:

* control and escape characters (ANSI/VT sequences that move the cursor or recolour a
  terminal, carriage returns, C1 controls, bidirectional overrides) are shown escaped
  (``\\x1b``), so a report can never be painted over;
* a number of more than 15 digits is shown in short form (``1.000e+308``);
* a file name of any bytes becomes text (undecodable bytes shown as ``\\xNN``);
* HTML gets its markup characters escaped; a CSV text cell never starts with a character a
  spreadsheet reads as a formula (``= + - @``, tab, CR) — numbers stay numbers.
"""

from __future__ import annotations

import hashlib
import html
import math
import os
import re
from typing import Any

__all__ = ["clean_text", "clean_data", "safe_name", "html_text", "csv_cell"]

_BIDI = "\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069"
# C0 controls but newline and tab, DEL, C1 controls, bidi controls, and lone surrogates
_UNSAFE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f" + _BIDI + "\ud800-\udfff]")
_LONG_NUMBER = re.compile(r"(?<![\w.])(\d{16,})(\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])")
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _escaped(m: re.Match[str]) -> str:
    c = m.group(0)
    n = ord(c)
    if 0xDC80 <= n <= 0xDCFF:  # a byte that was not UTF-8 (os.fsdecode's surrogateescape)
        return f"\\x{n - 0xDC00:02x}"
    return f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}"


def _short_number(m: re.Match[str]) -> str:
    text = m.group(0)
    try:
        value = float(text)
    except (OverflowError, ValueError):
        value = math.inf
    if math.isfinite(value):
        return f"{value:.4g}"
    digits = m.group(1)
    return f"{digits[0]}.{digits[1:4]}e+{len(digits) - 1}"


def clean_text(text: Any, *, lines: bool = True) -> str:
    """``text`` as a string with no control or escape characters and no endless numbers.

    ``lines=False`` also turns newlines and tabs into spaces (a one-line field)."""
    s = text if isinstance(text, str) else str(text)
    if not lines:
        s = s.replace("\n", " ").replace("\t", " ")
    s = _UNSAFE.sub(_escaped, s)
    return _LONG_NUMBER.sub(_short_number, s) if len(s) > 15 else s


def clean_data(value: Any) -> Any:
    """Every string inside plain data (dicts, lists) cleaned; keys too; numbers as they are."""
    if isinstance(value, str):
        return clean_text(value)
    if isinstance(value, dict):
        return {clean_text(k) if isinstance(k, str) else k: clean_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean_data(v) for v in value]
    return value


def safe_name(raw: str) -> str:
    """A submission's file or folder name as clean text, unique: a name that had to be changed
    gets the start of its bytes' digest appended, so two such names never collide."""
    shown = clean_text(raw, lines=False)
    if shown == raw:
        return raw
    digest = hashlib.sha256(os.fsencode(raw)).hexdigest()[:6]
    return f"{shown}-{digest}"


def html_text(text: Any) -> str:
    """Student text for an HTML page: cleaned, then ``< > & " '`` escaped."""
    return html.escape(clean_text(text))


def csv_cell(value: Any) -> Any:
    """A CSV cell: numbers stay numbers; text is cleaned and never read as a formula."""
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value)
    if isinstance(value, (int, float)):
        return value
    s = clean_text(value, lines=False)
    return "'" + s if s.startswith(_FORMULA_START) else s
