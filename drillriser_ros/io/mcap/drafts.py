"""Messages built from arrays, encoded without building per-element rclpy objects.

Building a ``visualization_msgs/MarkerArray`` the rclpy way costs one Python object per point
and per colour (hundreds per message), and a ``Marker`` constructs a dozen default
sub-messages. A recorder needs none of them, only the CDR bytes. Two helpers describe such a
message so that :func:`drillriser_ros.io.mcap.cdr.encode` writes exactly the bytes of the
rclpy message, straight from the arrays:

* :class:`PackedStructs` — a sequence of small all-float messages (``geometry_msgs/Point``,
  ``std_msgs/ColorRGBA``, ...) held as one ``(n, fields)`` array; CDR writes it as one packed
  block. It is a real :class:`~collections.abc.Sequence`: indexing or iterating yields the
  rclpy messages (made on demand), so code that reads ``marker.points[i].x`` still works.
* :class:`Draft` — a message given by some of its fields, the others as in a default
  instance of its class; :meth:`Draft.to_msg` makes the rclpy message when a publisher needs
  one. A field value wrapped in :class:`Frozen` (a constant) is encoded once and reused.

    pts = PackedStructs(Point, xyz)                 # xyz: [n, 3] [m]
    d = Draft(Marker, header=hdr, ns="riser", points=pts)
    encode(d) == encode(d.to_msg())                 # the same bytes

Nothing here imports ROS: the message classes are passed in.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

#: rosidl types a :class:`PackedStructs` element may have (all its fields of one of these).
FLOAT_TYPES = {"double": "<f8", "float": "<f4"}


@functools.lru_cache(maxsize=256)
def default_message(cls: type) -> Any:
    """A default instance of ``cls``, shared: read it, never change it."""
    return cls()


@functools.lru_cache(maxsize=256)
def field_names(cls: type) -> frozenset[str]:
    """The field names of message class ``cls``."""
    return frozenset(cls.get_fields_and_field_types())


@functools.lru_cache(maxsize=256)
def _float_fields(cls: type) -> tuple[tuple[str, ...], str]:
    fields = cls.get_fields_and_field_types()
    kinds = set(fields.values())
    if len(kinds) != 1 or next(iter(kinds)) not in FLOAT_TYPES:
        raise TypeError(f"{cls.__name__}: PackedStructs needs a message whose fields are all "
                        f"float32 or all float64, got {dict(fields)}")
    return tuple(fields), FLOAT_TYPES[next(iter(kinds))]


@functools.lru_cache(maxsize=256)
def _direct_maker(cls: type) -> Any:
    """A function making ``cls`` messages from rows of field values by filling their storage
    slots (``cls.__new__``, then ``_check_fields`` and ``_<field>`` set, as the generated
    ``__init__`` leaves them) instead of through that ``__init__``, whose keyword handling and
    property setters cost about 1 us an element; None when the class is not laid out as
    rosidl_generator_py lays out a message (the constructor is used then). The layout is
    checked, and one element made both ways must compare equal and print the same."""
    try:
        names, _ = _float_fields(cls)
        slots = tuple(f"_{n}" for n in names)
        if not all(s.isidentifier() for s in slots) or \
                set(getattr(cls, "__slots__", ())) != {*slots, "_check_fields"}:
            return None
        args = ", ".join(f"v{i}" for i in range(len(slots)))
        body = "; ".join(f"m.{s} = v{i}" for i, s in enumerate(slots))
        source = (f"def make(rows):\n    out = []\n    for {args}, in rows:\n"
                  f"        m = new(cls); m._check_fields = check; {body}\n"
                  f"        out.append(m)\n    return out\n")
        scope = {"new": cls.__new__, "cls": cls,
                 "check": default_message(cls)._check_fields}
        exec(source, scope)  # noqa: S102 - identifiers checked above
        make = scope["make"]
        values = [float(i + 1) / 3.0 for i in range(len(names))]
        made = make([values])[0]
        built = cls(**dict(zip(names, values, strict=True)))
        return make if made == built and repr(made) == repr(built) else None
    except Exception:  # noqa: BLE001 - any surprise: use the constructor
        return None


class PackedStructs(Sequence):
    """A sequence of ``cls`` messages held as one float64 array ``[n, fields]``.

    Columns are ``cls``'s fields in declaration order (``x, y, z`` for ``Point``;
    ``r, g, b, a`` for ``ColorRGBA``). Float32 fields are rounded to nearest when encoded,
    as ``struct.pack('<f', value)`` does for the rclpy message.
    """

    __slots__ = ("array", "dtype", "msg_class", "names")

    def __init__(self, msg_class: type, values: Any) -> None:
        names, dtype = _float_fields(msg_class)
        a = np.asarray(values, dtype=float)
        if a.ndim != 2 or a.shape[1] != len(names):
            raise ValueError(f"{msg_class.__name__} needs an [n, {len(names)}] array "
                             f"({', '.join(names)}), got shape {a.shape}")
        self.msg_class = msg_class
        self.names = names
        self.dtype = dtype
        self.array = a

    def __len__(self) -> int:
        return self.array.shape[0]

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        return self.msg_class(**dict(zip(self.names, self.array[index].tolist(), strict=True)))

    def __iter__(self) -> Iterator[Any]:
        cls, names = self.msg_class, self.names
        rows = self.array.tolist()
        make = _direct_maker(cls)
        if make is not None:  # the rosidl layout checked: fill the slots (5x faster)
            return iter(make(rows))
        if len(names) == 3:  # Point, Vector3: a literal dict is faster than dict(zip(...))
            a, b, c = names
            return iter([cls(**{a: x, b: y, c: z}) for x, y, z in rows])
        if len(names) == 4:  # ColorRGBA, Quaternion
            a, b, c, d = names
            return iter([cls(**{a: w, b: x, c: y, d: z}) for w, x, y, z in rows])
        return iter([cls(**dict(zip(names, row, strict=True))) for row in rows])

    def __eq__(self, other: object) -> bool:
        if isinstance(other, PackedStructs):
            return other.msg_class is self.msg_class and np.array_equal(self.array, other.array)
        if isinstance(other, Sequence) and not isinstance(other, (str, bytes)):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other,
                                                                           strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment] - mutable container, like list

    def packed(self) -> bytes:
        """The elements as CDR writes them: little endian, field after field, no padding."""
        return np.ascontiguousarray(self.array, dtype=self.dtype).tobytes()

    def __repr__(self) -> str:
        return f"PackedStructs({self.msg_class.__name__}, {len(self)} elements)"


class Rows(Sequence):
    """A sequence of ``msg_class`` messages given as tuples of field values, in field order
    (``diagnostic_msgs/KeyValue`` as ``(key, value)`` pairs): CDR writes the values straight
    from the tuples; indexing or iterating yields the rclpy messages."""

    __slots__ = ("msg_class", "names", "rows")

    def __init__(self, msg_class: type, rows: Sequence[tuple]) -> None:
        self.msg_class = msg_class
        self.names = tuple(msg_class.get_fields_and_field_types())
        self.rows = rows

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        return self.msg_class(**dict(zip(self.names, self.rows[index], strict=True)))

    def __repr__(self) -> str:
        return f"Rows({self.msg_class.__name__}, {len(self)} rows)"


class Draft:
    """A message of class ``msg_class`` given by some of its fields.

    Reading a field gives the given value, else the default instance's (shared, read-only).
    Values may be plain values, rclpy messages, other drafts, :class:`PackedStructs` or lists
    of these.
    """

    __slots__ = ("_given", "_msg_class")

    def __init__(self, msg_class: type, **fields: Any) -> None:
        if not field_names(msg_class).issuperset(fields):
            unknown = set(fields) - field_names(msg_class)
            raise AttributeError(f"{msg_class.__name__} has no field(s) {sorted(unknown)}")
        self._msg_class = msg_class
        self._given = fields

    @property
    def msg_class(self) -> type:
        """The rclpy message class this draft stands for."""
        return self._msg_class

    @property
    def given(self) -> Mapping[str, Any]:
        """The fields set on this draft."""
        return self._given

    def get_fields_and_field_types(self) -> dict[str, str]:
        """The field table of :attr:`msg_class`."""
        return self._msg_class.get_fields_and_field_types()

    def __getattr__(self, name: str) -> Any:
        given = self._given
        if name in given:
            return given[name]
        return getattr(default_message(self._msg_class), name)

    def to_msg(self) -> Any:
        """The rclpy message (new objects all the way down)."""
        msg = self._msg_class()
        for name, value in self._given.items():
            setattr(msg, name, _materialise(value))
        return msg

    def __repr__(self) -> str:
        return f"Draft({self._msg_class.__name__}, {sorted(self._given)})"


class _Wrapped:
    """A field value in a wrapper the encoder recognises; reads pass through to ``value``."""

    __slots__ = ("value",)

    def __getattr__(self, name: str) -> Any:  # reads pass through (``header.stamp``)
        return getattr(self.value, name)

    def __len__(self) -> int:
        return len(self.value)

    def __iter__(self) -> Iterator[Any]:
        return iter(self.value)


class Frozen(_Wrapped):
    """A field value that never changes (e.g. a cloud's ``PointField`` list), whose CDR
    bytes the encoder keeps: like a default, they depend only on the start offset mod 8."""

    __slots__ = ("_bytes",)

    def __init__(self, value: Any) -> None:
        self.value = value
        self._bytes: dict[tuple[int, int], bytes] = {}

    def encoded(self, encoder: Any, offset: int, header: bytes) -> bytes:
        """The bytes ``encoder`` writes for the value at ``offset`` (mod 8), cached."""
        key = (id(encoder), offset)
        b = self._bytes.get(key)
        if b is None:
            scratch = bytearray(header) + bytes(offset)
            encoder(scratch, self.value)
            b = self._bytes[key] = bytes(scratch[len(header) + offset:])
        return b

    def __repr__(self) -> str:
        return f"Frozen({self.value!r})"


class Mark(_Wrapped):
    """A field value that changes from message to message while its encoded size does not
    (a header stamp, a fixed number of points): :class:`~.cdr.Template` records where its
    bytes lie so later messages of the same layout are written by replacing them in place.
    Otherwise it encodes as ``value``."""

    __slots__ = ("name",)

    def __init__(self, name: str, value: Any) -> None:
        self.name = name
        self.value = value

    def __repr__(self) -> str:
        return f"Mark({self.name!r}, {self.value!r})"


def _materialise(value: Any) -> Any:
    if isinstance(value, (Frozen, Mark)):
        return _materialise(value.value)
    if isinstance(value, Draft):
        return value.to_msg()
    if isinstance(value, (PackedStructs, Rows)):
        return list(value)
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], (Draft, Frozen,
                                                                            Mark,
                                                                            PackedStructs,
                                                                            Rows)):
        return [_materialise(v) for v in value]
    if isinstance(value, tuple):
        return list(value)
    return value


def message_class(msg: Any) -> type:
    """The rclpy message class of a message or a :class:`Draft`."""
    return msg.msg_class if isinstance(msg, Draft) else type(msg)
