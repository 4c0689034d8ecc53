"""Fast, exact CDR encoding of rclpy messages for MCAP (``cdr`` message encoding).

Why not ``rclpy.serialization.serialize_message``: with the Jazzy wheels its output carries
uninitialised alignment padding and trailing bytes beyond the message, so payloads differ
between runs and strict decoders (``rosbags``) reject them. The generic schema-driven encoder
of ``mcap_ros2`` is exact but slow (about 15 ms for the riser markers). This module compiles,
per message class, an encoder from the class's own field table
(``get_fields_and_field_types()``): plain CDR, little endian, alignment relative to the end of
the 4-byte encapsulation header, zero padding, no trailing bytes. Primitive sequences are
packed in one call, sequences of small all-same-primitive structs (``Point``,
``ColorRGBA``, ...) in one ``struct.pack``, and such sequences given as one numpy array
(:class:`~.drafts.PackedStructs`) as one block of bytes.

    encode(msg) -> bytes        # compiled on first use per class, cached
    encode(Draft(Marker, ns="riser", points=PackedStructs(Point, xyz)))   # no rclpy objects

The encoder reads fields by attribute, so a :class:`~.drafts.Draft` (some fields given, the
rest from a default instance) encodes to exactly the bytes of the equivalent rclpy message.
"""

from __future__ import annotations

import array
import functools
import importlib
import operator
import re
import struct
from collections.abc import Callable
from itertools import chain
from typing import Any

import numpy as np

from . import schemas
from .drafts import Draft, Frozen, Mark, PackedStructs, Rows, default_message, message_class

#: Encapsulation header of little-endian plain CDR.
HEADER = b"\x00\x01\x00\x00"

#: rosidl type name -> (struct code, size [bytes]).
PRIMITIVES: dict[str, tuple[str, int]] = {
    "boolean": ("?", 1), "octet": ("B", 1), "char": ("B", 1), "uint8": ("B", 1),
    "int8": ("b", 1), "uint16": ("H", 2), "int16": ("h", 2), "uint32": ("I", 4),
    "int32": ("i", 4), "uint64": ("Q", 8), "int64": ("q", 8), "float": ("f", 4),
    "double": ("d", 8),
}
_SEQ = re.compile(r"^sequence<(.+?)(?:,\s*\d+)?>$")
_ARR = re.compile(r"^(.+)\[(\d+)\]$")
_STR = re.compile(r"^w?string(?:<=\d+)?$")
_ZEROS = bytes(8)

Encoder = Callable[[bytearray, Any], None]


class CdrError(TypeError):
    """A message class this encoder does not support (e.g. wstring fields)."""


def _align(buf: bytearray, size: int) -> None:
    pad = -(len(buf) - 4) % size
    if pad:
        buf += _ZEROS[:pad]


def _class(type_name: str) -> type:
    pkg, _, name = type_name.partition("/")
    name = name.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _octet(v: Any) -> int:
    if isinstance(v, (bytes, bytearray)):
        return v[0] if v else 0
    if isinstance(v, str):
        return ord(v) if v else 0
    return int(v)


def _scalar(tname: str) -> Encoder:
    code, size = PRIMITIVES[tname]
    packer = struct.Struct("<" + code).pack
    conv: Callable[[Any], Any] = _octet if tname in ("octet", "char") else (
        bool if tname == "boolean" else (float if code in "fd" else int))

    def enc(buf: bytearray, v: Any) -> None:
        if size > 1:
            _align(buf, size)
        buf += packer(conv(v))
    return enc


def _string(buf: bytearray, v: Any) -> None:
    data = v.encode("utf-8") if isinstance(v, str) else bytes(v)
    _align(buf, 4)
    buf += struct.pack("<I", len(data) + 1)
    buf += data
    buf += b"\x00"


def _primitive_block(tname: str) -> Callable[[bytearray, Any], int]:
    """Writes the elements of a primitive array (no count); returns the element count."""
    code, size = PRIMITIVES[tname]

    def enc(buf: bytearray, v: Any) -> int:
        if isinstance(v, array.array) and v.itemsize == size and v.typecode.lower() == \
                code.lower():
            data = v.tobytes()
            n = len(v)
        elif isinstance(v, (bytes, bytearray)) and size == 1:
            data, n = bytes(v), len(v)
        elif hasattr(v, "dtype"):  # numpy (fixed-size arrays in rclpy)
            a = np.ascontiguousarray(v, dtype="<" + (code if code != "?" else "?"))
            data, n = a.tobytes(), a.size
        else:
            items = list(v)
            if tname in ("octet", "char"):
                items = [_octet(x) for x in items]
            n = len(items)
            data = struct.pack(f"<{n}{code}", *items)
        if n and size > 1:
            _align(buf, size)
        buf += data
        return n
    return enc


def _flat_struct(cls: type) -> tuple[str, int, Callable[[Any], tuple]] | None:
    """(code, size, getter) when every field of ``cls`` is the same non-bool primitive."""
    fields = cls.get_fields_and_field_types()
    kinds = set(fields.values())
    if len(kinds) != 1:
        return None
    (kind,) = kinds
    if kind not in PRIMITIVES or kind in ("boolean", "octet", "char"):
        return None
    code, size = PRIMITIVES[kind]
    names = list(fields)
    getter = operator.attrgetter(*names) if len(names) > 1 else (
        lambda o, _n=names[0]: (getattr(o, _n),))
    return code * len(names), size, getter


def _field(ftype: str) -> Encoder:
    if ftype in PRIMITIVES:
        return _scalar(ftype)
    if _STR.match(ftype):
        if ftype.startswith("w"):
            raise CdrError("wstring fields are not supported")
        return _string
    m = _SEQ.match(ftype)
    if m:
        return _sequence(m.group(1))
    m = _ARR.match(ftype)
    if m:
        return _array(m.group(1), int(m.group(2)))
    return _fixed_struct(ftype) or class_encoder(_class(ftype))


def _fixed_layout(ftype: str) -> list[tuple[str, str, int]] | None:
    """[(attribute path, struct code, size)] of a fixed-size type: a numeric or boolean
    scalar, or a message made only of such (recursively), e.g. ``Time``, ``Pose``; else None."""
    if ftype in PRIMITIVES:
        if ftype in ("octet", "char"):
            return None
        code, size = PRIMITIVES[ftype]
        return [("", code, size)]
    if _STR.match(ftype) or _SEQ.match(ftype) or _ARR.match(ftype):
        return None
    table = _class(ftype).get_fields_and_field_types()
    if not table:
        return None
    out: list[tuple[str, str, int]] = []
    for name, sub in table.items():
        inner = _fixed_layout(sub)
        if inner is None:
            return None
        out += [(f"{name}.{p}" if p else name, code, size) for p, code, size in inner]
    return out


def _fixed_struct(ftype: str) -> Encoder | None:
    """One ``struct.pack`` for a fixed-size message field (``Time``, ``Pose``, ``Vector3``,
    ``ColorRGBA``...): the padding inside depends only on the start offset mod 8, so the 8
    possible layouts are compiled once. Values that do not pack (e.g. a float in an integer
    field) go through the per-field encoder, which converts them as before."""
    layout = _fixed_layout(ftype)
    if layout is None or len(layout) < 2:
        return None
    getter = operator.attrgetter(*(p for p, _, _ in layout))
    structs = []
    for start in range(8):
        fmt, pos = "<", start
        for _, code, size in layout:
            pad = -pos % size
            fmt += "x" * pad + code
            pos += pad + size
        structs.append(struct.Struct(fmt).pack)
    slow = class_encoder(_class(ftype))

    def enc(buf: bytearray, v: Any) -> None:
        try:
            buf += structs[(len(buf) - 4) % 8](*getter(v))
        except struct.error:
            slow(buf, v)
    return enc


def _sequence(inner: str) -> Encoder:
    count = struct.Struct("<I").pack
    if inner in PRIMITIVES:
        block = _primitive_block(inner)

        def enc_prim(buf: bytearray, v: Any) -> None:
            _align(buf, 4)
            pos = len(buf)
            buf += b"\0\0\0\0"
            n = block(buf, v)
            buf[pos:pos + 4] = count(n)
        return enc_prim
    if _STR.match(inner):
        def enc_str(buf: bytearray, v: Any) -> None:
            _align(buf, 4)
            buf += count(len(v))
            for s in v:
                _string(buf, s)
        return enc_str
    cls = _class(inner)
    flat = _flat_struct(cls)
    sub = class_encoder(cls)
    kinds = set(cls.get_fields_and_field_types().values())
    if len(kinds) == 1 and _STR.match(next(iter(kinds))) and not next(iter(kinds)).startswith("w"):
        names = list(cls.get_fields_and_field_types())  # e.g. KeyValue: strings only
        strings = operator.attrgetter(*names) if len(names) > 1 else (
            lambda o, _n=names[0]: (getattr(o, _n),))

        def enc_strings(buf: bytearray, v: Any) -> None:
            _align(buf, 4)
            buf += count(len(v))
            # the hot loop of diagnostics: every string starts 4-aligned (after the count,
            # then after the padding of the one before), so the parts are joined once
            parts = []
            pad = b""
            for item in (v.rows if type(v) is Rows else v):
                for text in (item if type(item) is tuple else strings(item)):
                    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
                    n = len(data) + 1
                    parts += (pad, count(n), data, b"\x00")
                    pad = _ZEROS[:-n % 4]
            buf += b"".join(parts)
        return enc_strings
    if flat is not None:
        code, size, getter = flat

        def enc_flat(buf: bytearray, v: Any) -> None:
            _align(buf, 4)
            buf += count(len(v))
            if isinstance(v, PackedStructs):  # one numpy block, no per-element objects
                if v.msg_class is not cls:
                    raise CdrError(f"packed {v.msg_class.__name__} where {cls.__name__} "
                                   "is declared")
                if len(v):
                    _align(buf, size)
                    buf += v.packed()
            elif v:
                _align(buf, size)
                buf += struct.pack(f"<{code * len(v)}", *chain.from_iterable(map(getter, v)))
        return enc_flat

    def enc_msgs(buf: bytearray, v: Any) -> None:
        _align(buf, 4)
        buf += count(len(v))
        for item in v:
            sub(buf, item)
    return enc_msgs


def _array(inner: str, size: int) -> Encoder:
    if inner in PRIMITIVES:
        block = _primitive_block(inner)

        def enc_prim(buf: bytearray, v: Any) -> None:
            if len(v) != size:
                raise ValueError(f"fixed array needs {size} elements, got {len(v)}")
            block(buf, v)
        return enc_prim
    if _STR.match(inner):
        def enc_str(buf: bytearray, v: Any) -> None:
            for s in v:
                _string(buf, s)
        return enc_str
    sub = class_encoder(_class(inner))

    def enc_msgs(buf: bytearray, v: Any) -> None:
        for item in v:
            sub(buf, item)
    return enc_msgs


@functools.lru_cache(maxsize=256)
def class_encoder(cls: type) -> Encoder:
    """The compiled encoder of one rclpy message class: ``enc(buffer, msg)``."""
    table = cls.get_fields_and_field_types()
    parts = [(name, _field(ftype)) for name, ftype in table.items()]
    if not parts:  # empty messages carry one uint8 (rosidl's structure_needs_at_least_one)
        def enc_empty(buf: bytearray, msg: Any) -> None:
            buf += b"\x00"
        return enc_empty

    # A draft is encoded by a plan per set of given fields: the given fields one by one, and
    # each run of consecutive unset fields as one block of bytes, the encoded defaults. Like
    # any value, a default's bytes depend only on the start offset mod 8 (alignment never
    # exceeds 8), so each block is computed once per offset.
    plans: dict[tuple[str, ...], list[tuple[str | None, Any]]] = {}
    blocks: dict[tuple[int, int], bytes] = {}

    def plan(keys: tuple[str, ...]) -> list[tuple[str | None, Any]]:
        segs: list[tuple[str | None, Any]] = []
        run: list[tuple[str, Encoder]] = []
        for name, f in parts:
            if name in keys:
                if run:
                    segs.append((None, tuple(run)))
                    run = []
                segs.append((name, f))
            else:
                run.append((name, f))
        if run:
            segs.append((None, tuple(run)))
        plans[keys] = segs
        return segs

    def block(run: tuple[tuple[str, Encoder], ...], k: int) -> bytes:
        scratch = bytearray(HEADER) + bytes(k)
        default = default_message(cls)
        for name, f in run:
            f(scratch, getattr(default, name))
        b = blocks[(id(run), k)] = bytes(scratch[len(HEADER) + k:])
        return b

    def enc(buf: bytearray, msg: Any) -> None:
        if type(msg) is Draft:
            given = msg.given
            keys = tuple(given)
            for name, f in plans.get(keys) or plan(keys):
                if name is None:
                    k = (len(buf) - 4) % 8
                    b = blocks.get((id(f), k))
                    buf += b if b is not None else block(f, k)
                    continue
                v = given[name]
                if type(v) is Frozen:
                    buf += v.encoded(f, (len(buf) - 4) % 8, HEADER)
                elif type(v) is Mark:
                    start = len(buf)
                    f(buf, v.value)
                    if _spans is not None:
                        _spans.append((v.name, start, len(buf), f, _block_size(v.value)))
                else:
                    f(buf, v)
            return
        for name, f in parts:
            f(buf, getattr(msg, name))
    return enc


def encode(msg: Any) -> bytes:
    """CDR bytes (with encapsulation header) of an rclpy message or a :class:`Draft`."""
    buf = bytearray(HEADER)
    class_encoder(message_class(msg))(buf, msg)
    return bytes(buf)


# where the Mark fields of the draft being encoded by Template went (None: not recording):
# (name, start, end, encoder, size of the trailing data block or -1)
_spans: list[tuple[str, int, int, Encoder, int]] | None = None


def _block_size(value: Any) -> int:
    """For a value a sequence field encodes as its count then one block of raw bytes at the
    end of its span (``PackedStructs``, ``bytes`` of a ``uint8[]``): the block's size; else
    -1. A later value with a block of the same size has the same count, so only the block's
    bytes change (:meth:`Template.render` writes them in place)."""
    if type(value) is PackedStructs:
        return len(value.packed())
    if type(value) is bytes:
        return len(value)
    return -1


class LayoutChanged(ValueError):
    """A value given to :meth:`Template.render` encodes to a different size than the one
    the template was made with: the caller needs a new template."""


class Template:
    """The CDR bytes of a draft whose :class:`~.drafts.Mark` fields change from message to
    message with their sizes kept (stamps, arrays of a fixed length).

    The draft is encoded once, recording the byte range of every marked field;
    :meth:`render` copies those bytes and encodes each marked field's new value into its
    range. Each value is encoded at the same offset as before (mod 8, which fixes its
    padding), so the bytes are those of encoding the whole message with the new values —
    provided the unmarked fields are the template's: the caller keys its templates on them.

        t = Template(Draft(JointState, header=Mark("header", hdr), name=names,
                           position=Mark("position", pos)))
        t.render({"header": hdr2, "position": pos2}) == encode(<the same draft with hdr2, pos2>)
    """

    def __init__(self, msg: Any) -> None:
        global _spans
        outer, _spans = _spans, []
        try:
            #: The bytes of the message the template was made from.
            self.base = encode(msg)
            spans = _spans
        finally:
            _spans = outer
        self.spans = tuple(spans)
        #: The names of the marked fields (a name may mark several fields).
        self.names = frozenset(name for name, *_ in spans)

    def render(self, values: dict[str, Any], cache: dict | None = None) -> bytes:
        """The message's bytes with each marked field set to ``values[name]``.

        A block value (``PackedStructs``, ``bytes``) of the template's size is copied into
        its place; any other value is encoded at its field's offset (mod 8, which fixes its
        padding) once per offset and copied in. ``cache`` (a dict the caller keeps, e.g. for
        the messages of one publication) shares those encodings between renders: an entry is
        used only for the very same value object.

        Raises
        ------
        LayoutChanged
            If a value's encoding has another size than the template's.
        """
        buf = bytearray(self.base)
        done: dict[tuple[str, int], tuple[Any, bytes]] = {} if cache is None else cache
        for name, start, end, f, block in self.spans:
            v = values[name]
            if block >= 0:
                kind = type(v)
                data = v.packed() if kind is PackedStructs else (v if kind is bytes else None)
                if data is not None:
                    if len(data) != block:
                        raise LayoutChanged(f"{name}: a block of {len(data)} bytes where the "
                                            f"template has {block}")
                    buf[end - block:end] = data
                    continue
            k = (start - 4) % 8
            hit = done.get((name, k))
            if hit is not None and hit[0] is v:
                seg = hit[1]
            else:
                scratch = bytearray(HEADER) + bytes(k)
                f(scratch, v)
                seg = bytes(scratch[4 + k:])
                done[(name, k)] = (v, seg)
            if len(seg) != end - start:
                raise LayoutChanged(f"{name}: {len(seg)} bytes where the template has "
                                    f"{end - start}")
            buf[start:end] = seg
        return bytes(buf)


# ------------------------------------------------------------------ the general path
def to_plain(msg: Any) -> Any:
    """An rclpy message as nested dicts / lists the schema-driven CDR encoder accepts.

    ``byte`` fields (rclpy gives ``bytes`` of length 1) become ints, fixed-size arrays (numpy
    in rclpy) lists; ``uint8[]`` stays bytes.
    """
    fields = getattr(msg, "get_fields_and_field_types", None)
    if fields is None:
        return msg
    out: dict[str, Any] = {}
    for name, ftype in fields().items():
        value = getattr(msg, name)
        if hasattr(value, "get_fields_and_field_types"):
            out[name] = to_plain(value)
        elif isinstance(value, list):
            out[name] = [to_plain(v) for v in value]
        elif ftype in ("octet", "char") and isinstance(value, (bytes, bytearray)):
            out[name] = value[0] if len(value) else 0
        elif ftype in ("octet", "char") and isinstance(value, str):
            out[name] = ord(value) if value else 0
        elif hasattr(value, "tolist") and not isinstance(value, (bytes, bytearray)):
            items = value.tolist()
            if ftype.startswith(("octet", "sequence<octet", "uint8", "sequence<uint8")):
                out[name] = bytes(items)
            else:
                out[name] = items
        else:
            out[name] = value
    return out


@functools.lru_cache(maxsize=128)
def cdr_encoder(type_name: str) -> Callable[[Any], bytes]:
    """A function message -> CDR bytes for ``pkg/msg/Type``, driven by the definition text.

    The slow, general path of :func:`encode_message` (see the module docstring for why not
    ``rclpy.serialization.serialize_message``). The output is exact and zero-padded.
    """
    from mcap_ros2._dynamic import serialize_dynamic  # mcap_ros2 is optional (slow path)

    name = schemas.full_name(type_name)
    encoders = serialize_dynamic(name, schemas.definition_text(name))
    raw = encoders[name]

    def encode(msg: Any) -> bytes:
        return bytes(raw(to_plain(msg)))

    return encode


def encode_message(msg: Any, type_name: str | None = None) -> bytes:
    """CDR bytes of a message (exact length, zero padding, the same bytes every run).

    rclpy messages go through the compiled encoder :func:`encode`; anything else
    (mappings, classes it does not support) through the schema-driven :func:`cdr_encoder`.
    """
    if hasattr(msg, "get_fields_and_field_types"):
        try:
            return encode(msg)
        except CdrError:
            if isinstance(msg, Draft):
                msg = msg.to_msg()
    return cdr_encoder(type_name or schemas.type_name_of(msg))(msg)
