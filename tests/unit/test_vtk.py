"""Round-trip tests for the VTK PolyData and collection writers."""

import base64
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from taichi_sph.io.vtk import read_vtp, write_pvd, write_vtp


def _sample_data(n_points: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(7)
    points = rng.random((n_points, 2))
    point_data = {
        "density": rng.random(n_points),
        "pressure32": rng.random(n_points).astype(np.float32),
        "velocity": rng.random((n_points, 2)),
        "position3": rng.random((n_points, 3)).astype(np.float32),
        "stress": rng.random((n_points, 2, 2)),
        "strain3": rng.random((n_points, 3, 3)),
        "material": rng.integers(-5, 5, n_points, dtype=np.int32),
        "particle_id": np.arange(n_points, dtype=np.int64) + 2**40,
        "is_boundary": rng.random(n_points) > 0.5,
    }
    return points, point_data


def test_vtp_round_trip_is_exact(tmp_path):
    n_points = 17
    points, point_data = _sample_data(n_points)
    path = tmp_path / "snap.vtp"
    write_vtp(path, points, point_data, field_data={"TIME": 0.125})

    read_points, read_data = read_vtp(path)

    expected_points = np.column_stack([points, np.zeros(n_points)])
    np.testing.assert_array_equal(read_points, expected_points)
    assert read_points.dtype == np.float64
    assert set(read_data) == set(point_data)

    np.testing.assert_array_equal(read_data["density"], point_data["density"])
    assert read_data["pressure32"].dtype == np.float32
    np.testing.assert_array_equal(read_data["pressure32"], point_data["pressure32"])

    velocity = read_data["velocity"]
    assert velocity.shape == (n_points, 3)
    np.testing.assert_array_equal(velocity[:, :2], point_data["velocity"])
    np.testing.assert_array_equal(velocity[:, 2], 0.0)
    np.testing.assert_array_equal(read_data["position3"], point_data["position3"])

    stress = read_data["stress"]
    assert stress.shape == (n_points, 9)
    stress_3x3 = stress.reshape(n_points, 3, 3)
    np.testing.assert_array_equal(stress_3x3[:, :2, :2], point_data["stress"])
    np.testing.assert_array_equal(stress_3x3[:, 2, :], 0.0)
    np.testing.assert_array_equal(stress_3x3[:, :, 2], 0.0)
    np.testing.assert_array_equal(read_data["strain3"], point_data["strain3"].reshape(n_points, 9))

    assert read_data["material"].dtype == np.int32
    np.testing.assert_array_equal(read_data["material"], point_data["material"])
    assert read_data["particle_id"].dtype == np.int64
    np.testing.assert_array_equal(read_data["particle_id"], point_data["particle_id"])
    assert read_data["is_boundary"].dtype == np.uint8
    np.testing.assert_array_equal(read_data["is_boundary"], point_data["is_boundary"].astype(np.uint8))


def test_vtp_xml_structure(tmp_path):
    n_points = 5
    points, point_data = _sample_data(n_points)
    path = tmp_path / "snap.vtp"
    write_vtp(path, points, point_data, field_data={"TIME": 1.5})

    root = ET.parse(path).getroot()  # raises if the XML is malformed
    assert root.tag == "VTKFile"
    assert root.attrib["type"] == "PolyData"
    assert root.attrib["header_type"] == "UInt64"
    assert root.attrib["byte_order"] == "LittleEndian"

    piece = root.find("PolyData/Piece")
    assert piece.attrib["NumberOfPoints"] == str(n_points)
    assert piece.attrib["NumberOfVerts"] == str(n_points)

    types = {a.attrib["Name"]: a.attrib["type"] for a in piece.iter("DataArray")}
    assert types["density"] == "Float64"
    assert types["pressure32"] == "Float32"
    assert types["material"] == "Int32"
    assert types["particle_id"] == "Int64"
    assert types["is_boundary"] == "UInt8"
    components = {a.attrib["Name"]: a.attrib["NumberOfComponents"] for a in piece.iter("DataArray")}
    assert components["velocity"] == "3"
    assert components["stress"] == "9"
    assert components["Points"] == "3"

    # Decode independently of read_vtp: UInt64 byte count, then the raw values.
    def decode(element: ET.Element, dtype: str) -> np.ndarray:
        raw = base64.b64decode(element.text)
        assert int(np.frombuffer(raw[:8], "<u8")[0]) == len(raw) - 8
        return np.frombuffer(raw[8:], dtype)

    verts = {a.attrib["Name"]: a for a in piece.find("Verts")}
    np.testing.assert_array_equal(decode(verts["connectivity"], "<i8"), np.arange(n_points))
    np.testing.assert_array_equal(decode(verts["offsets"], "<i8"), np.arange(1, n_points + 1))

    time_array = root.find("PolyData/FieldData/DataArray")
    assert time_array.attrib["Name"] == "TIME"
    assert time_array.attrib["NumberOfTuples"] == "1"
    np.testing.assert_array_equal(decode(time_array, "<f8"), [1.5])


def test_vtp_empty_and_3d_points(tmp_path):
    path = tmp_path / "empty.vtp"
    write_vtp(path, np.zeros((0, 3)), {"density": np.zeros(0)})
    points, data = read_vtp(path)
    assert points.shape == (0, 3)
    assert data["density"].shape == (0,)

    xyz = np.arange(12, dtype=np.float32).reshape(4, 3)
    write_vtp(path, xyz)
    points, data = read_vtp(path)
    assert points.dtype == np.float32
    np.testing.assert_array_equal(points, xyz)
    assert data == {}


def test_vtp_rejects_bad_shapes_and_dtypes(tmp_path):
    path = tmp_path / "bad.vtp"
    points = np.zeros((3, 2))
    with pytest.raises(ValueError, match="points"):
        write_vtp(path, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="rho"):
        write_vtp(path, points, {"rho": np.zeros(4)})
    with pytest.raises(ValueError, match="unsupported shape"):
        write_vtp(path, points, {"rho": np.zeros((3, 4))})
    with pytest.raises(TypeError, match="complex"):
        write_vtp(path, points, {"rho": np.zeros(3, dtype=np.complex128)})


def test_pvd_lists_snapshots(tmp_path):
    entries = [(0.0, "snap_0000.vtp"), (0.1, "snap_0001.vtp"), (1e-7, "sub dir/snap & co.vtp")]
    path = tmp_path / "run.pvd"
    write_pvd(path, entries)

    root = ET.parse(path).getroot()
    assert root.attrib["type"] == "Collection"
    datasets = root.findall("Collection/DataSet")
    assert [(float(d.attrib["timestep"]), d.attrib["file"]) for d in datasets] == entries
    assert all(d.attrib["group"] == "" and d.attrib["part"] == "0" for d in datasets)
