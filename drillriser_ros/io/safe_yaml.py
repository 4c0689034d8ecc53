"""The one YAML reader for files a user hands us: case files, sweep files, params files,
``--set`` values and case text stored in recordings.

YAML is a rich language; a case file needs very little of it. This reader refuses what a
case file never needs and what a hostile file uses to hurt the reader:

* anchors and aliases (``&a`` / ``*a``, also the ``<<`` merge key that needs them): a
  2.5 KB "billion laughs" chain of aliases expands to gigabytes;
* duplicate keys in a mapping (PyYAML keeps the last one silently);
* bytes that are not UTF-8 (a binary file would otherwise end in a traceback);
* nesting deeper than :data:`MAX_DEPTH` (100 000 nested brackets end PyYAML's recursive
  composer in a RecursionError);
* files larger than :data:`MAX_FILE_BYTES`, and anything that is not a regular file (a FIFO
  or ``/dev/zero`` would block or never end).

Every refusal is a :class:`~drillriser_ros.case.schema.ConfigError` of one line that names
the file (or the text's origin) and the reason, so the CLI ends with exit code 2.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import yaml

from ..case.schema import ConfigError

#: Largest YAML file read [bytes] (1 MiB: the shipped case files are about 1 KB; a measured
#: current profile of 10 000 rows is about 400 KB).
MAX_FILE_BYTES = 1 << 20
#: Deepest nesting of mappings and sequences [-] (a case file needs 4: section, sub-section,
#: profile table, row; sweep and params files need fewer than 8).
MAX_DEPTH = 32
#: Largest number of nodes (scalars, mappings, sequences) in one document [-].
MAX_NODES = 200_000


class _Refused(yaml.YAMLError):
    """A construct this reader does not accept (raised inside the loader)."""

    def __init__(self, reason: str, mark: Any = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.mark = mark


def _where(mark: Any) -> str:
    return "" if mark is None else f" at line {mark.line + 1}, column {mark.column + 1}"


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors, aliases, duplicate keys or deep nesting."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(f"aliases are not allowed (*{event.anchor})", event.start_mark)
        event = self.peek_event()
        if getattr(event, "anchor", None) is not None:
            raise _Refused(f"anchors are not allowed (&{event.anchor})", event.start_mark)
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise _Refused(f"more than {MAX_NODES} values", event.start_mark)
        nested = isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent))
        if nested:
            self._depth += 1
            if self._depth > MAX_DEPTH:
                raise _Refused(f"nested deeper than {MAX_DEPTH} levels", event.start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            if nested:
                self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise _Refused("merge keys (<<) are not allowed", key_node.start_mark)
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    raise _Refused("a mapping key must be a plain value",
                                   key_node.start_mark) from None
                if key in seen:
                    raise _Refused(f"duplicate key {_short(key)} (first at line "
                                   f"{seen[key].line + 1})", key_node.start_mark)
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def loads(text: str, origin: str) -> Any:
    """Parse YAML ``text`` with the strict rules above; ``origin`` names it in errors.

    Raises
    ------
    ConfigError
        One line: ``"<origin>: <reason>"``.
    """
    if len(text) > MAX_FILE_BYTES:
        raise ConfigError(f"{origin}: larger than {MAX_FILE_BYTES} bytes")
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - _StrictLoader is safe
    except _Refused as exc:
        raise ConfigError(f"{origin}: {exc.reason}{_where(exc.mark)}") from None
    except yaml.MarkedYAMLError as exc:
        problem = exc.problem or exc.context or "syntax error"
        raise ConfigError(f"{origin}: not valid YAML ({problem}"
                          f"{_where(exc.problem_mark)})") from None
    except yaml.YAMLError as exc:
        first = (str(exc).splitlines() or ["syntax error"])[0]
        raise ConfigError(f"{origin}: not valid YAML ({first})") from None
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops the composer long before
        raise ConfigError(f"{origin}: nested too deeply") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of more than 4300 digits
        raise ConfigError(f"{origin}: unreadable value ({_short(str(exc), 80)})") from None


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of a regular file of at most :data:`MAX_FILE_BYTES` bytes.

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError
        With a one-line message naming the file.
    ConfigError
        Not a regular file, too large, or not UTF-8.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} {p} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"{what} {p}: cannot be read ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(f"{what} {p} is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{what} {p}: not a regular file")
    if st.st_size > MAX_FILE_BYTES:
        raise ConfigError(f"{what} {p}: {st.st_size} bytes, larger than the limit of "
                          f"{MAX_FILE_BYTES} bytes")
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except PermissionError:
        raise PermissionError(f"{what} {p}: permission denied") from None
    except OSError as exc:
        raise ConfigError(f"{what} {p}: cannot be read ({exc.strerror})") from None
    with os.fdopen(fd, "rb") as fh:
        data = fh.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:  # grew after stat
        raise ConfigError(f"{what} {p}: larger than the limit of {MAX_FILE_BYTES} bytes")
    return decode(data, f"{what} {p}")


def decode(data: bytes, origin: str) -> str:
    """``data`` as UTF-8 text (a leading byte-order mark dropped) or a one-line ConfigError."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{origin}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                          f"{exc.start})") from None
    if "\x00" in text:
        raise ConfigError(f"{origin}: not a text file (NUL byte at offset "
                          f"{text.index(chr(0))})")
    return text


def load_file(path: str | Path, what: str = "file") -> Any:
    """Read and parse a YAML file with every rule of this module (``what`` names it)."""
    text = read_text(path, what)
    return loads(text, f"{what} {Path(path)}")


def check_params_files(ros_args: list[str]) -> None:
    """Read every ``--params-file FILE`` of a ROS argument list with the strict rules above.

    rcl parses params files itself (libyaml, in C); this check runs first so a params file
    that is too large, not UTF-8, nested too deep or full of aliases ends with one line
    before rcl sees it. Only the reading rules are checked here; rcl checks the contents.
    """
    for i, arg in enumerate(ros_args):
        if arg == "--params-file" and i + 1 < len(ros_args):
            load_file(ros_args[i + 1], "params file")
