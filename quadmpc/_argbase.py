"""The parts of the argument layer (``quadmpc.arguments``) that need nothing but the standard
library: ``ArgumentError`` and the bounded file reads. The binding's builder (``_binding``)
reads a drop's headers with them, also at install time, before numpy is there."""
from __future__ import annotations

import os

__all__ = ["DEFAULT_FILE_LIMIT", "DROP_FILE_LIMIT", "ArgumentError", "read_bounded", "read_text"]


class ArgumentError(ValueError):
    """A refused argument of the Python API: ``.argument`` is its name as the caller spells
    it, ``.rule`` the rule it broke (short text); ``str()`` is the one-line message."""

    def __init__(self, argument: str, rule: str, message: str | None = None) -> None:
        self.argument = argument
        self.rule = rule
        super().__init__(message if message is not None else f"{argument} must be {rule}")

    def __reduce__(self):          # pickles (process pools) with its attributes
        return (type(self), (self.argument, self.rule, str(self)))


#: the bound of a file read without one of its own (build outputs, reports)
DEFAULT_FILE_LIMIT = 256 * 2**20
#: the largest file of a drop read (model.json, headers, sources; the packaged ones are
#: below 64 kB each)
DROP_FILE_LIMIT = 16 * 2**20


def read_bounded(path, limit: int = DEFAULT_FILE_LIMIT, what: str = "such a file",
                 argument: str = "path") -> bytes:
    """The bytes of the file at ``path``, at most ``limit``: reads ``limit + 1`` bytes at
    most from any file (regular, device such as /dev/zero, pipe), never trusting
    ``st_size``. ArgumentError naming the file if it holds more or cannot be read."""
    name = os.fspath(path)
    rule = f"a file of at most {limit} bytes"
    try:
        with open(name, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ArgumentError(argument, "a readable file",
                            f"{name}: cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise ArgumentError(argument, rule, f"{name}: more than {limit} bytes, more than "
                                            f"{what} may have ({limit} bytes)")
    return data


def read_text(path, limit: int = DEFAULT_FILE_LIMIT, what: str = "such a file",
              encoding: str = "utf-8", argument: str = "path", errors: str = "strict") -> str:
    """``read_bounded`` decoded; ArgumentError naming the file if it is not that encoding.
    Line ends as ``Path.read_text`` gives them (universal newlines)."""
    data = read_bounded(path, limit, what, argument)
    try:
        text = data.decode(encoding, errors)
    except UnicodeDecodeError as exc:
        raise ArgumentError(argument, f"{encoding} text",
                            f"{os.fspath(path)}: not UTF-8 text: {exc}") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")
