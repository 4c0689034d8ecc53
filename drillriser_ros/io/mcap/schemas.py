"""ROS 2 message definitions (``ros2msg`` schema text) for MCAP files with the ``ros2`` profile.

A schema of the ``ros2`` profile is named ``pkg/msg/Type``, has encoding ``ros2msg`` and carries
the *full* definition: the type's own ``.msg`` text first, then every type it depends on
(recursively, each once), each after a separator line of 80 ``=`` and a line
``MSG: pkg/msg/Type``::

    std_msgs/Header header
    geometry_msgs/Point point
    ================================================================================
    MSG: std_msgs/msg/Header
    builtin_interfaces/Time stamp
    string frame_id
    ...

The ``.msg`` files come from the installed ROS packages (``share/<pkg>/msg/<Type>.msg`` under
each prefix of ``AMENT_PREFIX_PATH``, and under the Python prefix, where the ``ros-jazzy-*``
wheels install them). A definition whose dependencies are missing breaks readers such as
Foxglove, so :func:`check_definition` verifies that every referenced non-primitive type is
defined in the text.

Nothing here imports ROS: only files are read.
"""

from __future__ import annotations

import functools
import os
import re
import sys
from pathlib import Path

#: The separator line between definitions in a ros2msg schema (80 ``=``).
SEPARATOR = "=" * 80
#: Schema encoding of ROS 2 .msg definitions in MCAP.
SCHEMA_ENCODING = "ros2msg"
#: Message encoding of ROS 2 channels in MCAP.
MESSAGE_ENCODING = "cdr"
#: Built-in field types of the .msg language (``string<=N`` / ``wstring<=N`` are bounded forms).
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})

_ARRAY_SUFFIX = re.compile(r"\[[^\]]*\]$")
_BOUND_SUFFIX = re.compile(r"<=\d+$")
_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_RE = re.compile(rf"^({_NAME})(?:/(msg))?/({_NAME})$")


class SchemaError(LookupError):
    """A message type whose definition cannot be found or is incomplete."""


# ------------------------------------------------------------------ names
def split_type(name: str) -> tuple[str, str]:
    """``"geometry_msgs/msg/Point"`` or ``"geometry_msgs/Point"`` -> (package, type name)."""
    m = _TYPE_RE.match(name.strip())
    if not m:
        raise SchemaError(f"not a ROS message type name (pkg/msg/Type): {name!r}")
    return m.group(1), m.group(3)


def full_name(name: str) -> str:
    """The canonical ``pkg/msg/Type`` form of a message type name."""
    pkg, typ = split_type(name)
    return f"{pkg}/msg/{typ}"


def type_name_of(msg: object) -> str:
    """``pkg/msg/Type`` of a generated rclpy message class or instance.

    Generated classes live in modules named ``<pkg>.msg._<type>``.
    """
    cls = msg if isinstance(msg, type) else getattr(msg, "msg_class", type(msg))  # or a Draft
    module = getattr(cls, "__module__", "") or ""
    parts = module.split(".")
    if len(parts) < 2 or parts[1] != "msg":
        raise SchemaError(f"{cls!r} is not a generated ROS message class")
    return f"{parts[0]}/msg/{cls.__name__}"


def field_types(text: str, package: str) -> list[str]:
    """Non-primitive field types referenced by one .msg text, as ``pkg/msg/Type``, in order.

    Parameters
    ----------
    text
        The text of one .msg file (comments, constants and default values allowed).
    package
        The package the text belongs to: a bare ``Type`` refers to ``package/msg/Type``
        (a bare ``Header`` to ``std_msgs/msg/Header``, as in ROS 1 definitions).
    """
    found: list[str] = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]
        base = _BOUND_SUFFIX.sub("", _ARRAY_SUFFIX.sub("", token))
        if base in PRIMITIVE_TYPES:
            continue
        if "/" in base:
            name = full_name(base)
        elif base == "Header":
            name = "std_msgs/msg/Header"
        else:
            name = f"{package}/msg/{base}"
        if name not in found:
            found.append(name)
    return found


# ------------------------------------------------------------------ lookup
def search_prefixes() -> list[Path]:
    """Install prefixes searched for ``share/<pkg>/msg``: AMENT_PREFIX_PATH, then sys.prefix."""
    prefixes: list[Path] = []
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if p:
            prefixes.append(Path(p))
    for p in (sys.prefix, sys.base_prefix):
        prefixes.append(Path(p))
    seen: list[Path] = []
    for p in prefixes:
        if p not in seen:
            seen.append(p)
    return seen


def msg_file(name: str) -> Path:
    """Path of the installed ``.msg`` file of type ``name``.

    Raises
    ------
    SchemaError
        If no prefix has ``share/<pkg>/msg/<Type>.msg``.
    """
    pkg, typ = split_type(name)
    for prefix in search_prefixes():
        path = prefix / "share" / pkg / "msg" / f"{typ}.msg"
        if path.is_file():
            return path
    raise SchemaError(f"no definition of {pkg}/msg/{typ}: {pkg}/msg/{typ}.msg not found under "
                      f"share/ of {[str(p) for p in search_prefixes()]} (is AMENT_PREFIX_PATH "
                      "set to the venv prefix?)")


@functools.lru_cache(maxsize=256)
def msg_text(name: str) -> str:
    """The text of the installed ``.msg`` file of ``name``, without trailing blank lines."""
    return msg_file(name).read_text(encoding="utf-8").rstrip("\n") + "\n"


@functools.lru_cache(maxsize=256)
def definition_text(name: str) -> str:
    """The full ros2msg definition of ``name`` (``pkg/msg/Type``), dependencies included.

    The type's own text comes first; each dependency follows once, depth first, after the
    separator line and a ``MSG: pkg/msg/Type`` line (the layout rosbag2 writes).
    """
    root = full_name(name)
    seen = {root}
    parts = [msg_text(root)]

    def visit(type_name: str) -> None:
        pkg, _ = split_type(type_name)
        for dep in field_types(msg_text(type_name), pkg):
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f"{SEPARATOR}\nMSG: {dep}\n{msg_text(dep)}")
            visit(dep)

    visit(root)
    return "\n".join(parts)


# ------------------------------------------------------------------ checking
def split_definition(name: str, text: str) -> dict[str, str]:
    """Sections of a ros2msg definition: {``pkg/msg/Type``: its .msg text}.

    The first section belongs to ``name``; every later one names its type on a ``MSG:`` line.
    Accepts separators of 3 or more ``=`` and ``MSG: pkg/Type`` as well as ``pkg/msg/Type``.
    """
    sections: dict[str, str] = {}
    chunks = re.split(r"^={3,}[ \t]*$", text, flags=re.MULTILINE)
    for i, chunk in enumerate(chunks):
        body = chunk.strip("\n")
        m = re.match(r"^\s*MSG:\s*(\S+)[ \t]*$", body, flags=re.MULTILINE)
        if m and (i > 0 or body.lstrip().startswith("MSG:")):
            key = full_name(m.group(1))
            body = body[m.end():].lstrip("\n")
        elif i == 0:
            key = full_name(name)
        else:
            raise SchemaError(f"definition of {name}: section {i} has no 'MSG: pkg/msg/Type' "
                              "line")
        sections[key] = body
    return sections


def missing_types(name: str, text: str) -> list[str]:
    """Types referenced somewhere in the definition ``text`` of ``name`` but not defined in it."""
    sections = split_definition(name, text)
    missing: list[str] = []
    for type_name, body in sections.items():
        pkg, _ = split_type(type_name)
        for dep in field_types(body, pkg):
            if dep not in sections and dep not in missing:
                missing.append(dep)
    return missing


def check_definition(name: str, text: str) -> None:
    """Raise :class:`SchemaError` unless every referenced non-primitive type is defined.

    This is the strict check: a definition that passes can be decoded by a reader that has
    no ROS installation (Foxglove, ``mcap_ros2``, ``rosbags``).
    """
    missing = missing_types(name, text)
    if missing:
        raise SchemaError(f"definition of {full_name(name)} lacks {', '.join(missing)}")
