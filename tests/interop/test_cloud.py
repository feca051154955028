"""Point-cloud files with a real peer: Open3D reads the PCD and PLY files we write, and we read
the PCD and PLY files Open3D writes; numpy reads our CSV.

Ours: `examples/cloud_samples.rs` writes an unorganised cloud (500 points) and an organised
16 x 32 scan (ring, reflectivity, NaN no-return points) as PCD ascii/binary/binary_compressed,
PLY ascii/binary_little_endian and CSV, with `truth.json`; its `--read` mode prints what
`artuga::cloud::read` reads from any file, as JSON.

Coordinates are compared as float32, exactly: our text is the shortest decimal that reads back
to the same float32, so parsing it as a double and rounding to float32 gives the value we
wrote; binary files carry the float32 bits themselves.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from conftest import REPO, peer_module, run_example

np = peer_module("numpy")
o3d = peer_module("open3d")

# Where cargo builds it: CARGO_TARGET_DIR when set (absolute), else <repo>/target.
EXAMPLE = Path(os.environ.get("CARGO_TARGET_DIR") or REPO / "target") / "release" / "examples" / "cloud_samples"
OURS = [f"{shape}_{enc}.{ext}" for shape in ("unorganised", "organised")
        for enc, ext in [("ascii", "pcd"), ("binary", "pcd"), ("compressed", "pcd"),
                         ("ascii", "ply"), ("binary", "ply")]]


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    out = run_example("cloud_samples", tmp_path_factory.mktemp("clouds"))
    truth = json.loads((out / "truth.json").read_text())
    return out, truth


def truth_arrays(cloud):
    """(positions N x 3, intensity N, ring N, reflectivity N) as float32 / uint16 arrays."""
    rows = [[np.nan if v is None else v for v in p] for p in cloud["points"]]
    a = np.array(rows, dtype=np.float64)
    return (a[:, :3].astype(np.float32), a[:, 3].astype(np.float32),
            a[:, 4].astype(np.uint16), a[:, 5].astype(np.uint16))


def read_ours(*files: Path) -> list[dict]:
    """What artuga::cloud::read reads from each file (the example's --read mode)."""
    assert EXAMPLE.is_file(), f"{EXAMPLE} missing: the samples fixture builds it"
    result = subprocess.run([str(EXAMPLE), "--read", *map(str, files)], capture_output=True,
                            text=True, timeout=120, check=True)
    return [json.loads(line) for line in result.stdout.splitlines()]


@pytest.mark.parametrize("name", OURS)
def test_open3d_reads_our_points(samples, name):
    out, truth = samples
    shape = name.split("_")[0]
    positions, intensity, ring, reflectivity = truth_arrays(truth[shape])
    legacy = o3d.io.read_point_cloud(str(out / name), remove_nan_points=False,
                                     remove_infinite_points=False)
    theirs = np.asarray(legacy.points)
    assert theirs.shape == positions.shape, f"Open3D read {theirs.shape[0]} points of {positions.shape[0]}"
    np.testing.assert_array_equal(theirs.astype(np.float32), positions)
    if shape == "organised":
        assert np.isnan(theirs).any(axis=1).sum() == np.isnan(positions).any(axis=1).sum() > 0

    tensor = o3d.t.io.read_point_cloud(str(out / name))
    attributes = tensor.point
    assert "intensity" in attributes, f"Open3D sees no intensity in {name}: {list(attributes)}"
    theirs_i = attributes["intensity"].numpy().reshape(-1)
    np.testing.assert_array_equal(theirs_i.astype(np.float32), intensity)
    np.testing.assert_array_equal(attributes["positions"].numpy().astype(np.float32), positions)
    if shape == "organised":
        for field, want in [("ring", ring), ("reflectivity", reflectivity)]:
            assert field in attributes, f"Open3D sees no {field} in {name}: {list(attributes)}"
            np.testing.assert_array_equal(attributes[field].numpy().reshape(-1).astype(np.uint16), want)


@pytest.mark.parametrize("shape", ["unorganised", "organised"])
def test_numpy_reads_our_csv(samples, shape):
    """The first line is the header row (#17: it was a `# width W height H` comment, which
    CSV readers take as the header): numpy's loadtxt with skiprows=1 reads the numbers, and
    genfromtxt with names=True the columns by name."""
    out, truth = samples
    path = out / f"{shape}.csv"
    positions, intensity, ring, reflectivity = truth_arrays(truth[shape])
    header = path.read_text().splitlines()[0].split(",")
    organised = shape == "organised"
    want = ["x", "y", "z", "intensity"] + (["ring", "reflectivity", "row", "column"] if organised else [])
    assert header == want
    values = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64)
    assert values.shape == (positions.shape[0], len(header))
    np.testing.assert_array_equal(values[:, :3].astype(np.float32), positions)
    table = np.genfromtxt(path, delimiter=",", names=True, dtype=np.float64)
    assert table.shape == (positions.shape[0],)
    np.testing.assert_array_equal(table["intensity"].astype(np.float32), intensity)
    if organised:
        np.testing.assert_array_equal(table["ring"].astype(np.uint16), ring)
        np.testing.assert_array_equal(table["reflectivity"].astype(np.uint16), reflectivity)
        width, height = truth[shape]["width"], truth[shape]["height"]
        k = np.arange(width * height)
        np.testing.assert_array_equal(table["row"], k // width)
        np.testing.assert_array_equal(table["column"], k % width)


def test_render_lidar_writes_csv_by_its_extension_and_reads_it_back(tmp_path):
    """`render lidar --out scan.csv` with the default encoding (it was refused: "CSV is text
    only"), read by numpy as plain CSV and by `lidar detect`; a copy without the header row
    and one in the old commented layout read the same."""
    from conftest import run_artuga
    scan = tmp_path / "scan.csv"
    run_artuga("render", "lidar", "--kit", "--distance", "1.5", "--out", scan)
    text = scan.read_text()
    header = text.splitlines()[0].split(",")
    assert header[:4] == ["x", "y", "z", "intensity"] and header[-2:] == ["row", "column"], header
    values = np.loadtxt(scan, delimiter=",", skiprows=1)
    assert values.shape[1] == len(header) and values.shape[0] > 1000
    finite = values[np.isfinite(values[:, 0])]
    assert finite.shape[0] > 100
    width = int(values[:, header.index("column")].max()) + 1
    height = values.shape[0] // width
    body = text.split("\n", 1)[1]
    old = tmp_path / "old.csv"
    old.write_text(f"# width {width} height {height}\n" + ",".join(header[:-2]) + "\n"
                   + "\n".join(",".join(line.split(",")[:-2]) for line in body.splitlines()) + "\n")
    headerless = tmp_path / "headerless.csv"
    headerless.write_text("\n".join(",".join(line.split(",")[:4]) for line in body.splitlines()) + "\n")
    reports = [json.loads(run_artuga("lidar", "detect", "--json", f).stdout)[0]
               for f in (scan, old, headerless)]
    assert reports[0]["detections"], "the kit at 1.5 m is found"
    for report in reports:
        assert report["points"] == reports[0]["points"]
        assert [d["centre"] for d in report["detections"]] == [
            d["centre"] for d in reports[0]["detections"]]


def test_we_read_back_every_file_we_wrote_as_written(samples):
    out, truth = samples
    names = OURS + ["unorganised.csv", "organised.csv"]
    for name, got in zip(names, read_ours(*(out / n for n in names))):
        assert "error" not in got, got
        want = truth[name.split("_")[0].split(".")[0]]
        assert (got["width"], got["height"], got["fields"]) == (want["width"], want["height"], want["fields"]), name
        assert got["points"] == want["points"], name


# Open3D's own writers (tensor API, so the intensity attribute is written). Its ASCII PLY
# writer prints 6 significant digits, so that file reads back within a relative 1e-6 of the
# float32 written (half a unit in the 6th digit is 5e-6 relative at worst; we compare with
# Open3D's own reading of the same text instead, which must agree to the float32 bit).
OPEN3D_WRITES = [("ascii.pcd", dict(write_ascii=True)), ("binary.pcd", dict(write_ascii=False)),
                 ("compressed.pcd", dict(write_ascii=False, compressed=True)),
                 ("ascii.ply", dict(write_ascii=True)), ("binary.ply", dict(write_ascii=False))]


@pytest.mark.parametrize("name,options", OPEN3D_WRITES)
def test_we_read_what_open3d_writes(samples, tmp_path, name, options):
    rng = np.random.default_rng(7)
    positions = (rng.normal(size=(700, 3)) * [3.0, 2.0, 0.5]).astype(np.float32)
    intensity = rng.uniform(0, 4000, size=(700, 1)).astype(np.float32)
    cloud = o3d.t.geometry.PointCloud()
    cloud.point.positions = o3d.core.Tensor(positions)
    cloud.point.intensity = o3d.core.Tensor(intensity)
    path = tmp_path / f"open3d_{name}"
    assert o3d.t.io.write_point_cloud(str(path), cloud, **options), f"Open3D could not write {name}"
    (got,) = read_ours(path)
    assert "error" not in got, got
    assert (got["width"], got["height"]) == (700, 1)
    ours = np.array(got["points"], dtype=np.float64)
    if name == "ascii.ply":
        # What the 6-digit text says, as Open3D itself reads it back.
        back = o3d.t.io.read_point_cloud(str(path)).point
        positions = back["positions"].numpy().astype(np.float32)
        intensity = back["intensity"].numpy().astype(np.float32)
        np.testing.assert_allclose(positions, cloud.point.positions.numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(ours[:, :3].astype(np.float32), positions)
    np.testing.assert_array_equal(ours[:, 3].astype(np.float32), intensity.reshape(-1))


def test_open3d_files_without_intensity_are_a_one_line_error(tmp_path):
    legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.random.default_rng(1).normal(size=(50, 3))))
    path = tmp_path / "xyz_only.pcd"
    assert o3d.io.write_point_cloud(str(path), legacy, write_ascii=True)
    (got,) = read_ours(path)
    assert got.get("error", "").startswith(f"{path}: line "), got
    assert "no intensity field; allowed names: " in got["error"] and "\n" not in got["error"]
