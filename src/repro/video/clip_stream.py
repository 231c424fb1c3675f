"""Streaming a clip's frames: :class:`DepthWriter` writes depth frames, :class:`ClipReader` reads them.

The format (sidecar, file layout) is :mod:`repro.video.clip`. The reader checks every
promise of the sidecar while it streams: a colour file that cannot be opened, ends early or
runs long, a frame of another size, a depth archive that is corrupt, lacks frames or has frames
of another shape or type all raise :class:`~repro.errors.DataError` naming the file and the frame.
"""
from __future__ import annotations

import os
import zipfile
import zlib
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from repro.video.clip import ClipInfo
from repro.errors import DataError

__all__ = ["ClipReader", "DepthWriter", "depth_member"]


def depth_member(i: int) -> str:
    return f"d{i:05d}"


class DepthWriter:
    """Write depth frames one by one into a ``.npz`` (one deflated member per frame).

    Members get a fixed timestamp, so equal frames give byte-identical files. The archive is
    written under a temporary name; :meth:`close` renames it into place (a crash leaves no
    file under the final name).
    """

    def __init__(self, path: Path, *, level: int = 1):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}")
        self._zip = zipfile.ZipFile(self.tmp, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=level)
        self._level = level
        self.n = 0

    def write(self, depth: np.ndarray) -> None:
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise ValueError(f"depth frames must be 2-D uint16, got {depth.dtype} {depth.shape}")
        info = zipfile.ZipInfo(depth_member(self.n) + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info._compresslevel = self._level  # ZipInfo has no public setter for the level
        with self._zip.open(info, "w") as fh:
            np.lib.format.write_array(fh, np.ascontiguousarray(depth), allow_pickle=False)
        self.n += 1

    def close(self) -> None:
        self._zip.close()
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        self._zip.close()
        self.tmp.unlink(missing_ok=True)


class ClipReader:
    """Stream a clip's frames: ``for i, color, depth in ClipReader(info): ...``.

    Colour frames are ``(height, width, 3)`` uint8 BGR; depth frames ``(height, width)``
    uint16 (units of ``info.depth_scale_m``) or None for colour-only clips. One frame of each
    is in memory at a time. :attr:`frames_read` counts the frames delivered.

    Raises
    ------
    DataError
        Naming the colour or depth file and the frame, for any broken promise of the sidecar
        (see the module docstring). The check that the colour stream has exactly
        ``n_frames`` frames happens at the end of the iteration, so a consumer must not
        declare its output complete before the loop has finished.
    """

    def __init__(self, info: ClipInfo):
        self.info = info
        self.frames_read = 0

    def announced_frames(self) -> int | None:
        """``n_frames`` of the sidecar, else the container's frame count (may be approximate)."""
        if self.info.n_frames is not None:
            return self.info.n_frames
        import cv2

        cap = cv2.VideoCapture(str(self.info.color))
        try:
            n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if cap.isOpened() else 0
        finally:
            cap.release()
        return n or None

    def _open_depth(self):
        info = self.info
        if info.depth is None:
            return None, []
        src = str(info.depth)
        try:
            archive = np.load(info.depth, allow_pickle=False)
        except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
            raise DataError(f"not a readable depth archive (.npz) ({exc})", source=src) from exc
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise DataError("expected a .npz archive of per-frame depth arrays, got a single array", source=src)
        members = sorted(archive.files)
        expected = [depth_member(i) for i in range(len(members))]
        if members != expected:
            archive.close()
            raise DataError(
                f"members must be {expected[:2]}... (one per frame, numbered from 0); got {members[:3]}...",
                source=src,
            )
        if info.n_frames is not None and len(members) != info.n_frames:
            archive.close()
            raise DataError(
                f"holds {len(members)} depth frame(s) but the sidecar says n_frames={info.n_frames}", source=src
            )
        return archive, members

    def _depth_frame(self, archive, members, i: int) -> np.ndarray:
        src = str(self.info.depth)
        if i >= len(members):
            raise DataError(
                f"has {len(members)} depth frame(s) but the colour video {self.info.color.name} has more",
                source=src,
            )
        try:
            depth = archive[members[i]]
        except (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError, KeyError) as exc:
            raise DataError(f"depth frame {i} is corrupt ({exc})", source=src) from exc
        shape = (self.info.height, self.info.width)
        if depth.dtype != np.uint16 or depth.shape != shape:
            raise DataError(
                f"depth frame {i} is {depth.dtype} {depth.shape}; expected uint16 {shape} to match the colour frames",
                source=src,
            )
        return depth

    def __iter__(self) -> Iterator[tuple[int, np.ndarray, Optional[np.ndarray]]]:
        import cv2

        info = self.info
        src = str(info.color)
        if info.color.stat().st_size == 0:
            raise DataError("colour video is empty (0 bytes)", source=src)
        cap = cv2.VideoCapture(src)
        archive = None
        try:
            if not cap.isOpened():
                raise DataError("cannot be opened as a video by OpenCV (corrupt, truncated or unknown format)", source=src)
            archive, members = self._open_depth()
            self.frames_read = 0
            shape = (info.height, info.width, 3)
            while True:
                ok, color = cap.read()
                if not ok:
                    break
                i = self.frames_read
                if info.n_frames is not None and i >= info.n_frames:
                    raise DataError(
                        f"has more than the sidecar's n_frames={info.n_frames} frames", source=src
                    )
                if color.shape != shape:
                    raise DataError(f"frame {i} is {color.shape}; the sidecar says {shape}", source=src)
                depth = self._depth_frame(archive, members, i) if archive is not None else None
                self.frames_read += 1
                yield i, color, depth
            n = self.frames_read
            if n == 0:
                raise DataError("no frame could be decoded (empty or corrupt video)", source=src)
            if info.n_frames is not None and n != info.n_frames:
                raise DataError(
                    f"ended after {n} frame(s) but the sidecar says n_frames={info.n_frames} (truncated or corrupt)",
                    source=src,
                )
            if archive is not None and n != len(members):
                raise DataError(
                    f"holds {len(members)} depth frame(s) but the colour video {info.color.name} has {n}",
                    source=str(info.depth),
                )
        finally:
            cap.release()
            if archive is not None:
                archive.close()
