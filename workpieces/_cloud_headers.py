"""PLY / PCD header checks: how many points a header declares and how many the data holds.

Hand-written because open3d 0.20 only warns on a truncated PLY or ASCII PCD and returns the
declared number of points, padded with zeros; comparing the two counts catches that.
"""

from __future__ import annotations

import re
from pathlib import Path

from workpieces.cloud_error import CloudFileError

_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
    "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip


def point_counts(path: Path, suffix: str) -> tuple[int, int | None]:
    """(points the header declares, point rows the data holds or None when it cannot be told).

    Raises `CloudFileError` for a file that is not PLY / PCD, a PLY header without end_header
    and list properties on PLY vertices.
    """
    data = path.read_bytes()
    if suffix == ".ply" and data.split(b"\n", 1)[0].strip() != b"ply":
        raise _not_a(path, suffix, "first line is not 'ply'")
    pattern = rb"^element\s+vertex\s+(\d+)" if suffix == ".ply" else rb"^POINTS\s+(\d+)"
    declared = re.search(pattern, data[:4096], flags=re.MULTILINE)
    if declared is None:
        raise _not_a(path, suffix, "no point count in the header")
    return int(declared.group(1)), _rows_present(path, data, suffix)


def _not_a(path: Path, suffix: str, why: str) -> CloudFileError:
    kind = suffix[1:].upper()
    return CloudFileError(path, f"not a {kind} file ({why})")


def _rows_present(path: Path, data: bytes, suffix: str) -> int | None:
    marker = b"end_header" if suffix == ".ply" else b"\nDATA"
    at = data.find(marker)
    if at < 0:
        if suffix == ".ply":
            raise CloudFileError(path, "truncated: PLY header has no end_header")
        return None
    eol = data.find(b"\n", at + 1)
    if eol < 0:
        return 0
    header = data[:at].decode("latin-1")
    body = data[eol + 1 :]
    if suffix == ".pcd":
        mode = data[at + 5 : eol].decode("latin-1").strip()
        if mode != "ascii":
            return None  # open3d itself rejects truncated binary PCD
        return sum(1 for ln in body.splitlines() if ln.strip())
    fmt = re.search(r"^format\s+(\S+)", header, flags=re.MULTILINE)
    if fmt is None:
        return None
    if fmt.group(1) == "ascii":
        return sum(1 for ln in body.splitlines() if ln.strip())
    return _binary_ply_rows(path, header, len(body))


def _binary_ply_rows(path: Path, header: str, body_bytes: int) -> int | None:
    """Vertex records in a binary PLY body; None unless the vertex element comes first."""
    size = 0
    in_vertex = False
    for line in header.splitlines():
        tokens = line.split()
        if tokens[:1] == ["element"]:
            if in_vertex:
                break
            in_vertex = tokens[1:2] == ["vertex"]
            if not in_vertex:
                return None
        elif tokens[:1] == ["property"] and in_vertex:
            if tokens[1] == "list":
                raise CloudFileError(path, "list properties on vertices are not supported")
            if tokens[1] not in _PLY_SIZES:
                return None
            size += _PLY_SIZES[tokens[1]]
    return body_bytes // size if size else None
