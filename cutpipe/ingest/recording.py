"""The value types of a recording and the :class:`Recording` interface.

The readers live in :mod:`cutpipe.ingest.containers` (rosbags) and
:mod:`cutpipe.ingest.mcap_recording` (mcap); use
:func:`cutpipe.ingest.containers.open_recording`.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import TracebackType
from typing import Any, Literal, Self

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from cutpipe.core.errors import IngestError, library_reason

__all__ = [
    "Encoding",
    "Raw",
    "Recording",
    "TopicInfo",
    "default_typestore",
    "normalize_msgtype",
    "typestore_from_definition",
]

Encoding = Literal["cdr", "ros1"]
#: A serialized message as the container hands it out.
Raw = bytes | memoryview
#: What :func:`open_recording` accepts, for error messages.
_DEFAULT_STORES: dict[Encoding, Stores] = {"cdr": Stores.ROS2_HUMBLE, "ros1": Stores.ROS1_NOETIC}
#: The separator of the definitions in a concatenated ROS 2 IDL schema.
_IDL_SEP = "=" * 80 + "\n"


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a recording.

    Attributes
    ----------
    topic : str
    msgtype : str
        ROS 2 style name, ``pkg/msg/Type``.
    encoding : {'cdr', 'ros1'}
        Serialization of the raw messages.
    count : int
        Number of messages on the topic.
    """

    topic: str
    msgtype: str
    encoding: Encoding
    count: int


@cache
def default_typestore(encoding: Encoding) -> Typestore:
    """The typestore for recordings without embedded definitions (Humble or Noetic)."""
    return get_typestore(_DEFAULT_STORES[encoding])


def normalize_msgtype(name: str) -> str:
    """``pkg/Type`` (ROS 1) to ``pkg/msg/Type``; ROS 2 names are returned unchanged."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def typestore_from_definition(idl: bool, text: str, msgtype: str) -> Typestore:
    """A typestore of ``msgtype`` from the message definition a container embeds.

    Parameters
    ----------
    idl : bool
        True for a ROS 2 IDL definition (``ros2idl``, possibly several, each after a
        line of ``=`` and an ``IDL: name`` header), False for ``.msg`` text (ROS 2
        ``ros2msg`` or a ROS 1 definition with its ``MSG:`` sections).
    text : str
    msgtype : str
        ``pkg/msg/Type``; the definition must define it.

    Raises
    ------
    TypesysError
        rosbags cannot parse the definition (a service's ``---``, an unknown syntax).
    ValueError
        The definition parses but does not define ``msgtype``.
    """
    store = get_typestore(Stores.EMPTY)
    if idl:
        parts = (
            [p.split("\n", 1)[-1] for p in text.split(_IDL_SEP)[1:]]
            if text.startswith(_IDL_SEP)
            else [text]
        )
        for part in parts:
            store.register(get_types_from_idl(part))
    else:
        store.register(get_types_from_msg(text, msgtype))
    if msgtype not in store.types:
        raise ValueError(f"the definition does not define {msgtype}")
    return store


class Recording:
    """An open recording; use :func:`open_recording` and ``with``.

    Attributes
    ----------
    path : Path
    name : str
        The file name used in every error message.
    topics : dict of str to TopicInfo
        The topics the recording can deliver.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.name = path.name
        self.topics: dict[str, TopicInfo] = {}
        self._refused: dict[str, str] = {}
        self._stores: dict[str, Typestore] = {}
        #: What the container reader had to say (recovered data, dropped values), for the report.
        self.warnings: list[str] = []
        #: The recovery of a damaged container (what was kept and lost), None if intact.
        self.recovery: dict[str, Any] | None = None

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Release the file handles."""

    @property
    def refused(self) -> dict[str, str]:
        """Topics that are in the recording but cannot be read, and why.

        Such a topic (an unparseable message definition, e.g. a ROS 2 service event's;
        an unsupported encoding; mixed types) is listed here and never read; only a
        request for it (:meth:`raw_messages`, :meth:`deserialize`) is refused.
        """
        return dict(self._refused)

    def _check_topics(self, topics: Collection[str]) -> None:
        for topic in topics:
            if topic in self._refused:
                raise IngestError(f"{topic} in {self.name}: {self._refused[topic]}")
            if topic not in self.topics:
                have = ", ".join(sorted(self.topics)) or "none"
                raise IngestError(f"{self.name}: no topic {topic} (topics: {have})")

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, Raw]]:
        """Serialized messages of ``topics`` in log-time order, one row per message.

        Yields
        ------
        topic : str
        log_time_ns : int, nanoseconds
        raw : bytes or memoryview
            The message as serialized in the container (see ``TopicInfo.encoding``).
        """
        raise NotImplementedError

    def deserialize(self, raw: Raw, topic: str) -> object:
        """A rosbags message object from a raw message of ``topic``."""
        self._check_topics([topic])
        info = self.topics[topic]
        store = self._stores.get(topic) or default_typestore(info.encoding)
        try:
            if info.encoding == "ros1":
                return store.deserialize_ros1(raw, info.msgtype)
            return store.deserialize_cdr(raw, info.msgtype)
        except Exception as err:  # rosbags raises SerdeError, KeyError, struct.error, ...
            msg = (
                f"{topic} in {self.name}: cannot deserialize {info.msgtype} ({library_reason(err)})"
            )
            raise IngestError(msg) from err
