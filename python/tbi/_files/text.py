"""UTF-8 text of an input file, with the error every reader gives for other bytes."""

from __future__ import annotations

from tbi.errors import InputError


def decode_utf8(raw: bytes, *, file: str, error_type: type[InputError] = InputError) -> str:
    """``raw`` as UTF-8 text; other bytes raise ``error_type`` naming the file, line and byte."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error_type(f"not UTF-8 text (byte {exc.start})", file=file,
                         line=raw[:exc.start].count(b"\n") + 1) from None
