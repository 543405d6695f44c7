"""A run's replay buffer on disk, one segment file per checkpoint: each checkpoint writes only
the transitions added since the one before, where a copy of the whole buffer (hundreds of MB in
3D) cost as much again at every checkpoint.

Transitions are numbered by `ReplayBuffer.added`, from 0 in the buffer's life. The segment
`<first>-<end>.f32` in the run folder's replay/ holds transitions first..end-1: each field's
rows (`ReplayBuffer.FIELDS`, float32) one after the other. A checkpoint's record names the
segments that hold its buffer's transitions, with each one's CRC-32, and the buffer's counters.

A segment is never written again once a checkpoint may name it: the one a checkpoint adds is
written (and synced) before the checkpoint replaces the previous one, and the segments that no
transition held needs any more (overwritten in the ring, or emptied by a clear) are removed only
after that. So a run killed at any point leaves its last checkpoint's segments as they were, and
a resume from it continues bit for bit; a segment left by a checkpoint that was not completed is
written again, with the same transitions, when the resumed run gets there.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rl.learning.ddpg import ReplayBuffer
from rl.learning.run_dir import CheckpointError

__all__ = ["ReplayLog"]

SUFFIX = ".f32"


class ReplayLog:
    """The segments of the replay buffer in `folder` that the last checkpoint names."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.segments: list[dict[str, Any]] = []

    def append(self, buffer: ReplayBuffer) -> dict[str, Any]:
        """Write the transitions of `buffer` added since the last segment into a new one;
        returns the record of `buffer` for the next checkpoint (plain data). Until the
        checkpoint is written and `commit`ted, the last one's segments stay as they were."""
        held = buffer.added - buffer.size  # the oldest transition still in the buffer
        first = max(self.segments[-1]["end"] if self.segments else 0, held)
        segments = [s for s in self.segments if s["end"] > held]
        if buffer.added > first:
            segments.append(self._write(buffer, first, buffer.added))
        return {"pos": buffer.pos, "size": buffer.size, "added": buffer.added, "segments": segments}

    def commit(self, record: Mapping[str, Any]) -> None:
        """`record`'s checkpoint is written: its segments are the log's, and the others' files
        are removed."""
        self.segments = list(record["segments"])
        needed = {s["file"] for s in self.segments}
        for path in self.folder.glob(f"*{SUFFIX}"):
            if path.name not in needed:
                path.unlink()

    def load(self, record: Mapping[str, Any], buffer: ReplayBuffer) -> None:
        """Fill `buffer` from `record`'s segments; CheckpointError, in one line naming the
        file, for a segment that is missing, truncated or corrupted; ValueError for a record
        that does not fit `buffer`."""
        pos, size, added = record["pos"], record["size"], record["added"]
        if size > buffer.capacity:
            raise ValueError(f"{size} transitions do not fit in {buffer.capacity}")
        for segment in record["segments"]:
            first, end = segment["first"], segment["end"]
            held = max(first, added - size)
            rows = _rows(pos, added, buffer.capacity, held, end)
            fields = _read(self.folder / segment["file"], segment, buffer)
            for name, values in zip(ReplayBuffer.FIELDS, fields, strict=True):
                getattr(buffer, name)[rows] = values[held - first :]
        buffer.pos, buffer.size, buffer.added = pos, size, added
        self.segments = list(record["segments"])

    def _write(self, buffer: ReplayBuffer, first: int, end: int) -> dict[str, Any]:
        """Transitions first..end-1 of `buffer` into their segment file, synced; its record."""
        rows = _rows(buffer.pos, buffer.added, buffer.capacity, first, end)
        name = f"{first}-{end}{SUFFIX}"
        self.folder.mkdir(exist_ok=True)
        crc = 0
        with (self.folder / name).open("wb") as handle:
            for field in ReplayBuffer.FIELDS:
                payload = getattr(buffer, field)[rows].tobytes()
                handle.write(payload)
                crc = zlib.crc32(payload, crc)
            handle.flush()
            os.fsync(handle.fileno())
        return {"file": name, "first": first, "end": end, "crc32": crc}


def _rows(pos: int, added: int, capacity: int, first: int, end: int) -> np.ndarray:
    """The rows of transitions first..end-1 in a ring buffer whose next row is `pos` after
    `added` transitions."""
    return (pos - (added - np.arange(first, end))) % capacity


def _read(path: Path, segment: Mapping[str, Any], buffer: ReplayBuffer) -> list[np.ndarray]:
    """The fields of the segment file at `path`, each (transitions, width), checked against
    the length and CRC-32 of its record."""
    count = segment["end"] - segment["first"]
    widths = [getattr(buffer, name).shape[1] for name in ReplayBuffer.FIELDS]
    expected = count * sum(widths) * np.dtype(np.float32).itemsize
    try:
        payload = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing: the checkpoint's buffer needs it") from None
    if len(payload) != expected:
        raise CheckpointError(
            f"{path} is truncated or corrupted ({len(payload)} bytes where the checkpoint "
            f"expects {expected})"
        )
    if zlib.crc32(payload) != segment["crc32"]:
        raise CheckpointError(f"{path} is corrupted (its CRC-32 is not the checkpoint's)")
    values = np.frombuffer(payload, np.float32)
    bounds = np.cumsum([0, *(count * w for w in widths)])
    return [
        values[a:b].reshape(count, w)
        for a, b, w in zip(bounds[:-1], bounds[1:], widths, strict=True)
    ]
