"""Publishing flat ROS messages as CDR bytes (``avalon_drivers.core.cdr``) with rclpy's ``publish(bytes)``.

Why: publishing an avalon_msgs/AisReport the usual way costs ~13 us to build the Python
message (25 property setters and a nested Header) and ~20 us in ``publish`` (the C
conversion reads every field back through its Python property) per message, about as
much as decoding the sentence. Here the message is built as the rosbags dataclass of its
type (from `avalon_common.core.typestore`: the Jazzy store plus the installed avalon_msgs)
straight from a tuple of leaf values, serialised by ``Typestore.serialize_cdr`` (little
endian, as Fast DDS writes it), and ``publish(bytes)`` only hands the bytes to the
middleware.

`FastPublisher` checks the bytes against ``rclpy.serialization.serialize_message`` (the
middleware's own serializer) at start-up and falls back to ordinary messages if they ever
differ, so a different RMW or message definition cannot produce wrong bytes silently.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from rosbags.typesys.store import Typestore

from ..core.cdr import CdrError, CdrPacker, msg_from_values, msg_values


def same_wire(a: bytes, b: bytes, msg_cls: type, fields: Sequence[str]) -> bool:
    """True when two CDR serialisations of ``msg_cls`` have the same length and header and
    the middleware reads the same leaf ``fields`` back from both (NaN equal to NaN). Byte
    equality is too strict: the middleware leaves alignment padding uninitialised."""
    from rclpy.serialization import deserialize_message

    if len(a) != len(b) or a[:4] != b[:4]:
        return False
    va = msg_values(deserialize_message(a, msg_cls), fields)
    vb = msg_values(deserialize_message(b, msg_cls), fields)
    return all(x == y or (x != x and y != y) for x, y in zip(va, vb, strict=True))


class FastPublisher:
    """A publisher fed with leaf-value tuples, serialised by `CdrPacker` once verified.

    Args:
        node: the rclpy node; msg_cls, topic, qos: as for ``create_publisher``.
        fields: the dotted leaf names the values come in (see `CdrPacker.fields`).
        probes: value tuples on which the packer must reproduce ``serialize_message``
            (same length, same values read back) at start-up; use NaN, strings, non-zero fields.
        enabled: False forces ordinary messages.
        store: the rosbags typestore to serialise with (default `default_store`).

    Otherwise (type unknown to the typestore, fields not in wire order, bytes differ)
    ordinary messages are built with `msg_from_values` and published; ``fast`` tells which
    path is in use and ``reason`` why the fallback was taken.
    """

    def __init__(
        self,
        node: Any,
        msg_cls: type,
        topic: str,
        qos: Any,
        fields: Sequence[str],
        probes: Sequence[Sequence[Any]],
        enabled: bool = True,
        store: Typestore | None = None,
    ) -> None:
        from rclpy.serialization import serialize_message

        self.publisher = node.create_publisher(msg_cls, topic, qos)
        self.msg_cls = msg_cls
        self.fields = tuple(fields)
        self.fast = False
        self.reason = "" if enabled else "disabled by parameter"
        self._pack: Callable[[Sequence[Any]], bytes] | None = None
        if enabled:
            try:
                packer = CdrPacker(msg_cls, store)
                if packer.fields != self.fields:
                    raise CdrError(f"{packer.typename}: fields are not in wire order {packer.fields}")
                for values in probes:
                    reference = serialize_message(msg_from_values(msg_cls, self.fields, values))
                    if not same_wire(packer.pack(values), reference, msg_cls, self.fields):
                        raise CdrError(f"{packer.typename}: rosbags' bytes differ from the middleware's")
                self._pack, self.fast = packer.pack, True
            except CdrError as exc:
                self.reason = str(exc)

    def publish(self, values: Sequence[Any]) -> None:
        """Publish the message with these leaf values (CdrError if they do not fit)."""
        if self._pack is not None:
            self.publisher.publish(self._pack(values))
        else:
            self.publisher.publish(msg_from_values(self.msg_cls, self.fields, values))
