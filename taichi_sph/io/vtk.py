"""VTK XML writers for particle snapshots (``.vtp``) and time series (``.pvd``).

Particles are written as VTK PolyData whose cells are single vertices, which is
the form ParaView needs to show them as points and to run filters on them.
Arrays use the inline ``binary`` encoding: each ``DataArray`` holds the base64
encoding of a little-endian UInt64 byte count followed by the raw little-endian
values. This is much smaller and faster to parse than ``ascii`` while keeping a
snapshot a single self-contained file.

``read_vtp`` is a minimal reader for exactly what ``write_vtp`` produces; it
exists so tests (and quick scripts) can check snapshots without VTK installed.
"""

from __future__ import annotations

import base64
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import numpy as np

_HEADER_DTYPE = np.dtype("<u8")

# VTK type name -> little-endian numpy dtype, for every type write_vtp emits.
_VTK_TO_NUMPY: dict[str, np.dtype] = {
    "Float32": np.dtype("<f4"),
    "Float64": np.dtype("<f8"),
    "Int32": np.dtype("<i4"),
    "Int64": np.dtype("<i8"),
    "UInt8": np.dtype("u1"),
}


def _vtk_type_name(dtype: np.dtype, array_name: str) -> str:
    """Choose the VTK type that holds every value of ``dtype`` without loss."""
    if dtype == np.bool_:
        return "UInt8"
    if np.issubdtype(dtype, np.integer):
        if np.can_cast(dtype, np.int32):
            return "Int32"
        if np.can_cast(dtype, np.int64):
            return "Int64"
    elif np.issubdtype(dtype, np.floating):
        if np.can_cast(dtype, np.float32):
            return "Float32"
        if np.can_cast(dtype, np.float64):
            return "Float64"
    raise TypeError(f"array {array_name!r}: dtype {dtype} cannot be written to VTK")


def _encode_binary(values: np.ndarray) -> str:
    """Base64 of the UInt64 byte-count header followed by the raw data (one stream)."""
    raw = np.ascontiguousarray(values).tobytes()
    header = np.array(len(raw), dtype=_HEADER_DTYPE).tobytes()
    return base64.b64encode(header + raw).decode("ascii")


def _data_array(
    parent: ET.Element, name: str, values: np.ndarray, n_components: int
) -> ET.Element:
    """Append a binary ``DataArray`` holding ``values`` (already shaped (N, n_components))."""
    type_name = _vtk_type_name(values.dtype, name)
    element = ET.SubElement(
        parent,
        "DataArray",
        type=type_name,
        Name=name,
        NumberOfComponents=str(n_components),
        format="binary",
    )
    element.text = _encode_binary(values.astype(_VTK_TO_NUMPY[type_name], copy=False))
    return element


def _as_components(name: str, values: np.ndarray, n_points: int) -> tuple[np.ndarray, int]:
    """Flatten a per-point array into VTK components.

    Scalars stay one component, 2D vectors are padded to 3 components and 2x2
    tensors are embedded in the upper-left corner of a 3x3 tensor, because
    ParaView only treats 3-component arrays as vectors and 9-component arrays
    as tensors.
    """
    if values.shape[:1] != (n_points,):
        raise ValueError(
            f"point_data {name!r}: expected {n_points} rows, got shape {values.shape}"
        )
    shape = values.shape[1:]
    if shape == ():
        return values, 1
    if shape in ((2,), (3,)):
        padded = np.zeros((n_points, 3), dtype=values.dtype)
        padded[:, : shape[0]] = values
        return padded, 3
    if shape in ((2, 2), (3, 3)):
        padded = np.zeros((n_points, 3, 3), dtype=values.dtype)
        padded[:, : shape[0], : shape[1]] = values
        return padded.reshape(n_points, 9), 9
    raise ValueError(
        f"point_data {name!r}: unsupported shape {values.shape}; "
        "expected (N,), (N,2), (N,3), (N,2,2) or (N,3,3)"
    )


def _points_as_xyz(points: np.ndarray) -> np.ndarray:
    """Return (N,3) floating coordinates; 2D points are placed in the z=0 plane."""
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ValueError(f"points must have shape (N,2) or (N,3), got {points.shape}")
    if not np.issubdtype(points.dtype, np.floating):
        points = points.astype(np.float64)
    xyz = np.zeros((points.shape[0], 3), dtype=points.dtype)
    xyz[:, : points.shape[1]] = points
    return xyz


def _write_xml(root: ET.Element, path: str | os.PathLike[str]) -> None:
    """Write ``root`` as an indented UTF-8 XML document with a declaration."""
    tree = ET.ElementTree(root)
    ET.indent(tree)
    tree.write(path, encoding="utf-8", xml_declaration=True)


def write_vtp(
    path: str | os.PathLike[str],
    points: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    field_data: Mapping[str, float] | None = None,
) -> None:
    """Write particles as a VTK XML PolyData file of vertex cells.

    ``points`` is (N,2) or (N,3). ``point_data`` maps names to per-point arrays of
    shape (N,), (N,2), (N,3), (N,2,2) or (N,3,3); bool arrays become UInt8,
    integers Int32/Int64 and floats Float32/Float64 depending on their dtype.
    ``field_data`` maps names to single float values stored with the dataset
    (e.g. ``{"TIME": t}``, which ParaView uses as the snapshot time).
    """
    xyz = _points_as_xyz(np.asarray(points))
    n_points = xyz.shape[0]

    root = ET.Element(
        "VTKFile",
        type="PolyData",
        version="1.0",
        byte_order="LittleEndian",
        header_type="UInt64",
    )
    poly_data = ET.SubElement(root, "PolyData")

    if field_data:
        field_block = ET.SubElement(poly_data, "FieldData")
        for name, value in field_data.items():
            element = _data_array(field_block, name, np.array([float(value)]), 1)
            element.set("NumberOfTuples", "1")

    piece = ET.SubElement(
        poly_data,
        "Piece",
        NumberOfPoints=str(n_points),
        NumberOfVerts=str(n_points),
        NumberOfLines="0",
        NumberOfStrips="0",
        NumberOfPolys="0",
    )

    point_block = ET.SubElement(piece, "PointData")
    for name, values in (point_data or {}).items():
        components, n_components = _as_components(name, np.asarray(values), n_points)
        _data_array(point_block, name, components, n_components)

    _data_array(ET.SubElement(piece, "Points"), "Points", xyz, 3)

    verts = ET.SubElement(piece, "Verts")
    _data_array(verts, "connectivity", np.arange(n_points, dtype=np.int64), 1)
    _data_array(verts, "offsets", np.arange(1, n_points + 1, dtype=np.int64), 1)

    _write_xml(root, path)


def write_pvd(
    path: str | os.PathLike[str], entries: Sequence[tuple[float, str]]
) -> None:
    """Write a ParaView collection listing ``(time, file)`` snapshots.

    File names are stored as given, so they should be relative to the ``.pvd``
    file's directory for the collection to stay valid when moved.
    """
    root = ET.Element(
        "VTKFile", type="Collection", version="0.1", byte_order="LittleEndian"
    )
    collection = ET.SubElement(root, "Collection")
    for time, filename in entries:
        ET.SubElement(
            collection,
            "DataSet",
            timestep=repr(float(time)),
            group="",
            part="0",
            file=str(filename),
        )
    _write_xml(root, path)


def _decode_data_array(element: ET.Element) -> np.ndarray:
    """Decode one binary ``DataArray`` into an (N,) or (N, components) array."""
    dtype = _VTK_TO_NUMPY[element.attrib["type"]]
    encoded = base64.b64decode("".join((element.text or "").split()))
    header_size = _HEADER_DTYPE.itemsize
    n_bytes = int(np.frombuffer(encoded[:header_size], dtype=_HEADER_DTYPE)[0])
    raw = encoded[header_size:]
    if len(raw) != n_bytes:
        raise ValueError(
            f"DataArray {element.get('Name')!r}: header says {n_bytes} bytes, "
            f"found {len(raw)}"
        )
    values = np.frombuffer(raw, dtype=dtype).copy()
    n_components = int(element.get("NumberOfComponents", "1"))
    return values if n_components == 1 else values.reshape(-1, n_components)


def read_vtp(path: str | os.PathLike[str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read a file written by ``write_vtp``: (N,3) points and its point data.

    Vectors come back as (N,3) and tensors as (N,9), i.e. as stored on disk.
    Only the subset of the format that ``write_vtp`` emits is supported.
    """
    piece = ET.parse(path).getroot().find("PolyData/Piece")
    if piece is None:
        raise ValueError(f"{os.fspath(path)}: no PolyData/Piece element")
    points_element = piece.find("Points/DataArray")
    if points_element is None:
        raise ValueError(f"{os.fspath(path)}: no Points array")
    points = _decode_data_array(points_element).reshape(-1, 3)
    point_data = {
        element.attrib["Name"]: _decode_data_array(element)
        for element in piece.findall("PointData/DataArray")
    }
    return points, point_data
