"""Two-way binary serialization: one ``serialize(self, ar)`` per type, for writing and reading alike.

See :mod:`loligo.serialize.archive` for the archive and ``docs/serialize.md`` for the byte layout.
"""

from loligo.serialize.archive import MAX_DEPTH, Archive, ArchiveError, Serializable
from loligo.serialize.files import dumps, load, loads, save

__all__ = ["MAX_DEPTH", "Archive", "ArchiveError", "Serializable", "dumps", "load", "loads", "save"]
