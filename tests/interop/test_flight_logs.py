"""Recorded flights (#22) written by the real tools, read by artuga.

The writers are Foxglove's Python `mcap` with `mcap-ros2-support` (ROS 2 messages in CDR,
chunked with zstd, lz4 or no compression, and an unchunked file) and `rosbags` (ROS 1 bags
with bz2, lz4 or no chunk compression; rosbag2 in its MCAP and its sqlite3 storage). The flights carry our
own renders: visual frames (sensor_msgs/Image mono8, rgb8, bgr8 with padded rows, and
CompressedImage png and jpeg), a thermal frame as mono16, a LiDAR scan (PointCloud2, organised
64 x 1024 with NaN no-returns, padded points, either byte order) and the visual camera's
CameraInfo.

What must hold, exactly (no tolerance: the bytes are the same, only the container differs):
- `artuga log extract` gives every frame pixel for pixel and every cloud point for point
  (positions, intensities, rings bit for bit; NaN where there was no return);
- `artuga detect FLIGHT --topic` and `artuga lidar detect FLIGHT --topic` give the same
  detections as `detect` / `lidar detect` on the extracted files (every field but the time
  taken), and with the log's CameraInfo the same poses as with the camera file;
- `log info` gives the topics, types and counts written;
- a window (--start/--end) gives the messages inside it, and only those.
"""

from __future__ import annotations

import io
import json
import struct
import subprocess

import pytest

from conftest import artuga_bin, peer_module, run_artuga

np = peer_module("numpy")
cv2 = peer_module("cv2")
mcap_writer = peer_module("mcap.writer")
mcap_ros2_writer = peer_module("mcap_ros2.writer")
mcap_ros2_dynamic = peer_module("mcap_ros2._dynamic")
rosbags_rosbag1 = peer_module("rosbags.rosbag1")
rosbags_rosbag2 = peer_module("rosbags.rosbag2")
rosbags_typesys = peer_module("rosbags.typesys")

T0 = 1_700_000_000_000_000_000  # the flight's first stamp, ns since the epoch
PERIOD = 200_000_000  # 5 Hz, the paper's camera rate

SEP = "=" * 80 + "\n"
HEADER = (SEP + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
          + SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n")
IMAGE_DEF = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
             "uint8 is_bigendian\nuint32 step\nuint8[] data\n" + HEADER)
COMPRESSED_DEF = "std_msgs/Header header\nstring format\nuint8[] data\n" + HEADER
INFO_DEF = ("std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
            "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
            "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n" + HEADER + SEP
            + "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\n"
            "uint32 height\nuint32 width\nbool do_rectify\n")
CLOUD_DEF = ("std_msgs/Header header\nuint32 height\nuint32 width\n"
             "sensor_msgs/PointField[] fields\nbool is_bigendian\nuint32 point_step\n"
             "uint32 row_step\nuint8[] data\nbool is_dense\n" + HEADER + SEP
             + "MSG: sensor_msgs/PointField\nstring name\nuint32 offset\nuint8 datatype\n"
             "uint32 count\n")


def stamp(ns):
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def header(ns, frame):
    return {"stamp": stamp(ns), "frame_id": frame}


def read_pcd(path):
    """Our binary PCD (x y z intensity [ring] [reflectivity]) as a dict of numpy arrays."""
    raw = path.read_bytes()
    end = raw.index(b"DATA binary\n") + len(b"DATA binary\n")
    head = dict(line.split(" ", 1) for line in raw[:end].decode().strip().splitlines()
                if not line.startswith("#"))
    names = head["FIELDS"].split()
    sizes = [int(s) for s in head["SIZE"].split()]
    types = head["TYPE"].split()
    dtype = np.dtype([(n, {("F", 4): "<f4", ("U", 2): "<u2"}[(t, s)])
                      for n, s, t in zip(names, sizes, types)])
    width, height = int(head["WIDTH"]), int(head["HEIGHT"])
    points = np.frombuffer(raw[end:], dtype=dtype, count=width * height)
    return {n: points[n] for n in names}, width, height


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    d = tmp_path_factory.mktemp("renders")
    run_artuga("camera", "preset", "visual", "--out", d / "visual.yaml")
    visual = []
    for i, (distance, yaw) in enumerate([(1.2, 0), (1.5, 15), (1.8, -20), (2.2, 30)]):
        out = d / f"visual{i}.png"
        run_artuga("render", "--dict", "4x4_50", "--id", "7", "--size", "220mm", "--distance",
                   str(distance), "--yaw", str(yaw), "--blur", "0.6", "--noise", "2",
                   "--out", out)
        visual.append(out)
    thermal = d / "thermal.png"
    run_artuga("render", "thermal", "--kind", "artuga", "--distance", "2", "--out", thermal)
    cloud = d / "scan.pcd"
    run_artuga("render", "lidar", "--kind", "artuga", "--distance", "3", "--out", cloud)
    return {"dir": d, "visual": visual, "thermal": thermal, "cloud": cloud,
            "camera": d / "visual.yaml"}


def gray(path):
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert img is not None and img.ndim == 2, path
    return img


def colour_of(g):
    """An RGB image from a gray one, each channel different (so a swap is seen)."""
    return np.dstack([g, 255 - g, g // 2]).astype(np.uint8)


def thermal16_of(g):
    """A 16-bit frame from the 8-bit thermal render (low byte varying, so byte order shows)."""
    return (g.astype(np.uint16) * 256 + (np.arange(g.size).reshape(g.shape) % 251)).astype(np.uint16)


def camera_info(camera_yaml):
    text = camera_yaml.read_text()
    # The preset has no distortion; its K is in camera_matrix.data (OpenCV YAML).
    import re
    data = re.search(r"camera_matrix:.*?data:\s*\[([^\]]*)\]", text, re.S).group(1)
    k = [float(v) for v in data.replace("\n", " ").split(",")]
    dist = re.search(r"distortion_coefficients:.*?data:\s*\[([^\]]*)\]", text, re.S).group(1)
    d = [float(v) for v in dist.replace("\n", " ").split(",")]
    size = (int(re.search(r"image_width:\s*(\d+)", text).group(1)),
            int(re.search(r"image_height:\s*(\d+)", text).group(1)))
    return k, d, size


def cloud_message(cloud_path, ns, big_endian=False):
    """A PointCloud2 of our scan: x y z f32 at 0 4 8, 4 pad bytes, intensity f32 at 16, ring
    u16 at 20, 10 pad bytes: point_step 32; each row padded by 64 bytes."""
    fields, width, height = read_pcd(cloud_path)
    order = ">" if big_endian else "<"
    dtype = np.dtype({"names": ["x", "y", "z", "intensity", "ring"],
                      "formats": [order + "f4"] * 4 + [order + "u2"],
                      "offsets": [0, 4, 8, 16, 20], "itemsize": 32})
    points = np.zeros(width * height, dtype=dtype)
    for n in ["x", "y", "z", "intensity"]:
        points[n] = fields[n]
    points["ring"] = fields.get("ring", np.zeros(width * height, np.uint16))
    rows = points.tobytes()
    row_step = 32 * width + 64
    data = b"".join(rows[r * 32 * width:(r + 1) * 32 * width] + b"\xab" * 64
                    for r in range(height))
    return {
        "header": header(ns, "os_sensor"), "height": height, "width": width,
        "fields": [{"name": n, "offset": o, "datatype": t, "count": 1}
                   for n, o, t in [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 16, 7),
                                   ("ring", 20, 4)]],
        "is_bigendian": big_endian, "point_step": 32, "row_step": row_step,
        "data": data, "is_dense": False,
    }, fields


def image_message(ns, frame, img, encoding, pad=0):
    if img.ndim == 2 and img.dtype == np.uint16:
        rows = img.astype("<u2").reshape(img.shape[0], -1).view(np.uint8)
    else:
        rows = img.reshape(img.shape[0], -1)
    if encoding == "bgr8":
        rows = img[:, :, ::-1].reshape(img.shape[0], -1)
    step = rows.shape[1] + pad
    data = b"".join(bytes(r) + b"\x55" * pad for r in rows)
    return {"header": header(ns, frame), "height": img.shape[0], "width": img.shape[1],
            "encoding": encoding, "is_bigendian": 0, "step": step, "data": data}


def flight_messages(renders):
    """(topic, type, definition, message, log_time) in time order, and what each decodes to."""
    out = []
    expect = {}
    k, d, (w, h) = camera_info(renders["camera"])
    info = {"header": header(T0, "camera"), "height": h, "width": w,
            "distortion_model": "plumb_bob", "d": d, "k": k,
            "r": [1, 0, 0, 0, 1, 0, 0, 0, 1], "p": [k[0], 0, k[2], 0, 0, k[4], k[5], 0, 0, 0, 1, 0],
            "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}}
    out.append(("/camera/camera_info", "sensor_msgs/msg/CameraInfo", INFO_DEF, info, T0))
    for i, path in enumerate(renders["visual"]):
        ns = T0 + i * PERIOD
        g = gray(path)
        out.append(("/camera/image_raw", "sensor_msgs/msg/Image", IMAGE_DEF,
                    image_message(ns, "camera", g, "mono8"), ns))
        expect.setdefault("/camera/image_raw", []).append(g)
        c = colour_of(g)
        encoding = ["rgb8", "bgr8"][i % 2]
        out.append(("/camera/colour", "sensor_msgs/msg/Image", IMAGE_DEF,
                    image_message(ns, "camera", c, encoding, pad=3 * (i % 2) + 1), ns))
        expect.setdefault("/camera/colour", []).append(c)
        ok, png = cv2.imencode(".png", g)
        out.append(("/camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage",
                    COMPRESSED_DEF, {"header": header(ns, "camera"), "format": "png",
                                     "data": png.tobytes()}, ns))
        ok, jpg = cv2.imencode(".jpg", g, [cv2.IMWRITE_JPEG_QUALITY, 95])
        out.append(("/camera/jpeg", "sensor_msgs/msg/CompressedImage", COMPRESSED_DEF,
                    {"header": header(ns, "camera"), "format": "jpeg", "data": jpg.tobytes()}, ns))
        expect.setdefault("/camera/jpeg", []).append(jpg.tobytes())
    t16 = thermal16_of(gray(renders["thermal"]))
    out.append(("/thermal/image_raw", "sensor_msgs/msg/Image", IMAGE_DEF,
                image_message(T0 + 50_000_000, "thermal", t16, "mono16"), T0 + 50_000_000))
    expect["/thermal/image_raw"] = [t16]
    for j, big in enumerate([False, True]):
        ns = T0 + j * 100_000_000 + 30_000_000
        msg, fields = cloud_message(renders["cloud"], ns, big_endian=big)
        out.append(("/ouster/points", "sensor_msgs/msg/PointCloud2", CLOUD_DEF, msg, ns))
        expect.setdefault("/ouster/points", []).append(fields)
    out.sort(key=lambda m: m[4])
    return out, expect


def write_mcap(path, messages, compression, *, chunked=True):
    kinds = mcap_writer.CompressionType
    comp = {"zstd": kinds.ZSTD, "lz4": kinds.LZ4, "none": kinds.NONE}[compression]
    with open(path, "wb") as f:
        if chunked:
            # Small chunks: a flight of many chunks, so the index picks some and skips others.
            w = mcap_ros2_writer.Writer(f, chunk_size=256 * 1024, compression=comp)
            schemas = {}
            for topic, type_name, definition, msg, ns in messages:
                if type_name not in schemas:
                    schemas[type_name] = w.register_msgdef(type_name, definition)
                w.write_message(topic, schemas[type_name], msg, log_time=ns, publish_time=ns)
            w.finish()
        else:
            w = mcap_writer.Writer(f, use_chunking=False, compression=comp)
            w.start(profile="ros2", library="test")
            schemas, channels, encoders = {}, {}, {}
            for topic, type_name, definition, msg, ns in messages:
                if type_name not in schemas:
                    schemas[type_name] = w.register_schema(type_name, "ros2msg", definition.encode())
                    encoders[type_name] = mcap_ros2_dynamic.serialize_dynamic(
                        type_name, definition)[type_name]
                if topic not in channels:
                    channels[topic] = w.register_channel(topic, "cdr", schemas[type_name])
                w.add_message(channels[topic], log_time=ns, publish_time=ns, sequence=0,
                              data=encoders[type_name](msg))
            w.finish()


@pytest.fixture(scope="module")
def flight(renders):
    return flight_messages(renders)


def extract(log, topic, out, *extra):
    run_artuga("log", "extract", log, "--topic", topic, "--out", out, *extra)
    return sorted(out.iterdir())


def check_frames(log, expect, tmp, *, jpeg=True, thermal=True):
    """Every topic's extracted frames and clouds equal what was written."""
    for topic in ["/camera/image_raw", "/camera/image_raw/compressed"]:
        files = extract(log, topic, tmp / topic.strip("/").replace("/", "_"))
        assert len(files) == len(expect["/camera/image_raw"]), topic
        for f, g in zip(files, expect["/camera/image_raw"]):
            assert np.array_equal(cv2.imread(str(f), cv2.IMREAD_UNCHANGED), g), f
    files = extract(log, "/camera/colour", tmp / "colour")
    for f, c in zip(files, expect["/camera/colour"]):
        rgb = cv2.cvtColor(cv2.imread(str(f), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGR2RGB)
        assert np.array_equal(rgb, c), f
    if thermal:
        files = extract(log, "/thermal/image_raw", tmp / "thermal")
        assert len(files) == 1
        got = cv2.imread(str(files[0]), cv2.IMREAD_UNCHANGED)
        assert got.dtype == np.uint16 and np.array_equal(got, expect["/thermal/image_raw"][0])
    files = extract(log, "/ouster/points", tmp / "points")
    assert len(files) == len(expect["/ouster/points"])
    for f, want in zip(files, expect["/ouster/points"]):
        got, width, height = read_pcd(f)
        assert (width, height) == (1024, 64) or width * height == len(want["x"])
        for n in ["x", "y", "z", "intensity"]:
            # Bit for bit, NaN included (the no-returns).
            assert np.array_equal(got[n].view(np.uint32), want[n].view(np.uint32)), n
        if "ring" in want:
            assert np.array_equal(got["ring"], want["ring"])


def detections(stdout):
    """The detections of JSON lines, without the time taken."""
    out = []
    for line in stdout.splitlines():
        report = json.loads(line)
        out.append(report["detections"])
    return out


def artuga_ok(*args):
    return run_artuga(*args).stdout


@pytest.mark.parametrize("compression,chunked", [("zstd", True), ("lz4", True),
                                                 ("none", True), ("none", False)])
def test_mcap_from_mcap_ros2_reads_frames_and_clouds_exactly(flight, tmp_path, compression,
                                                            chunked):
    messages, expect = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, compression, chunked=chunked)
    info = json.loads(artuga_ok("log", "info", log, "--json"))
    counts = {t["topic"]: t["count"] for t in info["topics"]}
    assert counts == {"/camera/camera_info": 1, "/camera/image_raw": 4, "/camera/colour": 4,
                      "/camera/image_raw/compressed": 4, "/camera/jpeg": 4,
                      "/thermal/image_raw": 1, "/ouster/points": 2}
    assert info["indexed"] == chunked
    # Chunks with no compression are named "" in MCAP; log info says "none".
    assert info["compression"] == ([compression] if chunked else [])
    assert info["duration_s"] == pytest.approx(0.6, abs=1e-9)
    check_frames(log, expect, tmp_path)


def test_detections_from_the_log_equal_those_from_the_files(flight, renders, tmp_path):
    messages, expect = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, "zstd")
    camera = renders["camera"]
    # Visual: mono8 and png against the rendered files, with poses from the camera file and
    # from the log's CameraInfo (the same K, so the same poses).
    files = [str(p) for p in renders["visual"]]
    want = [r["detections"] for r in
            json.loads(artuga_ok("detect", *files, "--dict", "4x4_50", "--camera", camera,
                                 "--length", "0.22", "--json"))]
    assert all(len(d) == 1 and d[0]["id"] == 7 for d in want)
    for topic in ["/camera/image_raw", "/camera/image_raw/compressed"]:
        got = detections(artuga_ok("detect", log, "--topic", topic, "--dict", "4x4_50",
                                   "--length", "0.22", "--json"))
        assert got == want, topic
        got = detections(artuga_ok("detect", log, "--topic", topic, "--dict", "4x4_50",
                                   "--camera", camera, "--length", "0.22", "--json"))
        assert got == want, topic
    # JPEG: the same bytes as a file.
    jpgs = []
    for i, b in enumerate(expect["/camera/jpeg"]):
        p = tmp_path / f"j{i}.jpg"
        p.write_bytes(b)
        jpgs.append(str(p))
    want = [r["detections"] for r in json.loads(artuga_ok("detect", *jpgs, "--dict", "4x4_50",
                                                         "--json"))]
    assert detections(artuga_ok("detect", log, "--topic", "/camera/jpeg", "--dict", "4x4_50",
                                "--json")) == want
    # Colour frames: the same detections as the extracted RGB PNGs.
    files = [str(p) for p in extract(log, "/camera/colour", tmp_path / "colour")]
    want = [r["detections"] for r in json.loads(artuga_ok("detect", *files, "--dict", "4x4_50",
                                                         "--json"))]
    assert detections(artuga_ok("detect", log, "--topic", "/camera/colour", "--dict", "4x4_50",
                                "--json")) == want
    # LiDAR: the scan, little- and big-endian, as the rendered PCD.
    want = json.loads(artuga_ok("lidar", "detect", renders["cloud"], "--json"))[0]["detections"]
    assert want, "the render holds a marker"
    got = detections(artuga_ok("lidar", "detect", log, "--topic", "/ouster/points", "--json"))
    assert got == [want, want]


def test_detections_written_as_image_annotations_read_back_by_mcap(flight, tmp_path):
    """`detect FLIGHT --out-mcap`: Foxglove's Python reader finds one JSON
    foxglove.ImageAnnotations per frame on TOPIC/detections at the frame's log time, each
    marker's outline the detection's corners (exactly: the same doubles through JSON) and its
    label the id."""
    mcap_reader = peer_module("mcap.reader")
    messages, _ = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, "zstd")
    out = tmp_path / "detections.mcap"
    lines = [json.loads(l) for l in artuga_ok("detect", log, "--topic", "/camera/image_raw",
                                               "--dict", "4x4_50", "--json", "--out-mcap",
                                               out).splitlines()]
    assert len(lines) == 4 and all(len(l["detections"]) == 1 for l in lines)
    with open(out, "rb") as f:
        got = [(schema.name, schema.encoding, channel.topic, channel.message_encoding,
                message.log_time, json.loads(message.data))
               for schema, channel, message in mcap_reader.make_reader(f).iter_messages()]
    assert len(got) == len(lines)
    for (schema, schema_encoding, topic, encoding, log_time, msg), line in zip(got, lines):
        assert (schema, schema_encoding) == ("foxglove.ImageAnnotations", "jsonschema")
        assert (topic, encoding) == ("/camera/image_raw/detections", "json")
        assert log_time == line["log_time_ns"]
        stamp = msg["points"][0]["timestamp"]
        assert stamp["sec"] * 10**9 + stamp["nsec"] == line["stamp_ns"]
        assert [[[p["x"], p["y"]] for p in a["points"]] for a in msg["points"]] == \
            [d["corners"] for d in line["detections"]]
        assert all(a["type"] == 2 for a in msg["points"])  # LINE_LOOP
        assert [t["text"] for t in msg["texts"]] == [f"id {d['id']}" for d in line["detections"]]
    # Refused without a log, and for a path that is not .mcap: exit 2, nothing written.
    bad = subprocess.run([str(artuga_bin()), "detect", str(log), "--topic", "/camera/image_raw",
                          "--dict", "4x4_50", "--out-mcap", str(tmp_path / "d.json")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "out-mcap" in bad.stderr
    assert not (tmp_path / "d.json").exists()


def read_scene_updates(path):
    """(topic, log time, message) of every foxglove.SceneUpdate in an MCAP file, by Foxglove's
    Python reader, checking the schema and encodings on the way."""
    mcap_reader = peer_module("mcap.reader")
    out = []
    with open(path, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            assert (schema.name, schema.encoding) == ("foxglove.SceneUpdate", "jsonschema")
            assert channel.message_encoding == "json"
            out.append((channel.topic, message.log_time, json.loads(message.data)))
    return out


def stamp_of(entity_or_deletion):
    t = entity_or_deletion["timestamp"]
    return t["sec"] * 10**9 + t["nsec"]


def test_lidar_and_fuse_write_scene_updates_read_back_by_mcap(flight, tmp_path):
    """`lidar detect FLIGHT --out-mcap`: one foxglove.SceneUpdate per scan on
    TOPIC/detections at the scan's log time, in the cloud's frame, one box per detection at
    its centre (the same doubles through JSON), the marker's side across, labelled with its
    id; `fuse FLIGHT --out-mcap`: one per time of the track on /artuga/fused, a ball at the
    fused position in the reference sensor's frame, none where nothing was fused. Both delete
    the earlier entities first; both refuse a path that is not .mcap (exit 2, nothing
    written)."""
    messages, _ = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, "zstd")
    frame_of = {topic: m["header"]["frame_id"] for topic, _, _, m, _ in messages
                if isinstance(m, dict) and "header" in m}
    out = tmp_path / "lidar.mcap"
    lines = [json.loads(l) for l in artuga_ok("lidar", "detect", log, "--topic", "/ouster/points",
                                               "--json", "--out-mcap", out, "--threads", "2"
                                               ).splitlines()]
    assert lines and any(l["detections"] for l in lines)
    got = read_scene_updates(out)
    assert len(got) == len(lines)
    for (topic, log_time, msg), line in zip(got, lines):
        assert topic == "/ouster/points/detections"
        assert log_time == line["log_time_ns"]
        assert [d["type"] for d in msg["deletions"]] == [1]  # ALL
        assert len(msg["entities"]) == len(line["detections"])
        for e, d in zip(msg["entities"], line["detections"]):
            assert stamp_of(e) == line["stamp_ns"]
            assert e["frame_id"] == frame_of["/ouster/points"]
            (cube,) = e["cubes"]
            p = cube["pose"]["position"]
            assert [p["x"], p["y"], p["z"]] == d["centre"]
            assert (cube["size"]["x"], cube["size"]["y"]) == (0.22, 0.22)
            q = cube["pose"]["orientation"]
            assert abs(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 - 1) < 1e-12
            assert [t["text"] for t in e["texts"]] == [f"id {d['id']}"]
    out = tmp_path / "fused.mcap"
    track = [json.loads(l) for l in artuga_ok(
        "fuse", log, "--visual-topic", "/camera/image_raw", "--lidar-topic", "/ouster/points",
        "--length", "0.22", "--out-mcap", out).splitlines()]
    got = read_scene_updates(out)
    assert len(got) == len(track) and any(t["position"] for t in track)
    for (topic, log_time, msg), t in zip(got, track):
        assert (topic, log_time) == ("/artuga/fused", t["stamp_ns"])
        if t["position"] is None:
            assert msg["entities"] == []
            continue
        (e,) = msg["entities"]
        assert stamp_of(e) == t["stamp_ns"]
        assert e["frame_id"] == frame_of["/camera/image_raw"]  # the reference: most messages
        (ball,) = e["spheres"]
        p = ball["pose"]["position"]
        assert [p["x"], p["y"], p["z"]] == t["position"]
        assert e["texts"][0]["text"] == f"fused ({' '.join(t['contributed'])})"
    for cmd in (["lidar", "detect", str(log), "--topic", "/ouster/points"],
                ["fuse", str(log), "--lidar-topic", "/ouster/points"]):
        bad = subprocess.run([str(artuga_bin()), *cmd, "--out-mcap", str(tmp_path / "d.json")],
                             capture_output=True, text=True)
        assert bad.returncode == 2 and "out-mcap" in bad.stderr
        assert not (tmp_path / "d.json").exists()


def test_window_reads_only_the_messages_inside_it(flight, tmp_path):
    messages, _ = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, "lz4")
    lines = artuga_ok("detect", log, "--topic", "/camera/image_raw", "--dict", "4x4_50",
                      "--start", "0.1", "--end", "0.45", "--json").splitlines()
    stamps = [json.loads(l)["stamp_ns"] for l in lines]
    assert stamps == [T0 + PERIOD, T0 + 2 * PERIOD]
    csv = artuga_ok("detect", log, "--topic", "/camera/image_raw", "--dict", "4x4_50",
                    "--csv").splitlines()
    assert csv[0].startswith("time_s,stamp_ns,topic,id,")
    assert len(csv) == 5 and all(",7," in row for row in csv[1:])


def ros1_messages(flight):
    """The flight's images and clouds as rosbags' ROS 1 message objects."""
    typestore = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS1_NOETIC)
    T = typestore.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]
    out = []
    for topic, type_name, _, msg, ns in flight:
        h = Header(seq=0, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9),
                   frame_id=msg["header"]["frame_id"])
        if type_name == "sensor_msgs/msg/Image":
            obj = T[type_name](header=h, height=msg["height"], width=msg["width"],
                               encoding=msg["encoding"], is_bigendian=0, step=msg["step"],
                               data=np.frombuffer(msg["data"], np.uint8))
        elif type_name == "sensor_msgs/msg/PointCloud2":
            PF = T["sensor_msgs/msg/PointField"]
            obj = T[type_name](header=h, height=msg["height"], width=msg["width"],
                               fields=[PF(name=f["name"], offset=f["offset"],
                                          datatype=f["datatype"], count=1)
                                       for f in msg["fields"]],
                               is_bigendian=msg["is_bigendian"], point_step=msg["point_step"],
                               row_step=msg["row_step"],
                               data=np.frombuffer(msg["data"], np.uint8), is_dense=False)
        elif type_name == "sensor_msgs/msg/CompressedImage":
            obj = T[type_name](header=h, format=msg["format"],
                               data=np.frombuffer(msg["data"], np.uint8))
        else:
            continue
        out.append((topic, type_name, obj, ns))
    return typestore, out


@pytest.mark.parametrize("compression", ["bz2", "lz4", "none"])
def test_ros1_bag_from_rosbags_reads_frames_and_clouds_exactly(flight, renders, tmp_path,
                                                               compression):
    messages, expect = flight
    typestore, msgs = ros1_messages(messages)
    log = tmp_path / "flight.bag"
    writer = rosbags_rosbag1.Writer(log)
    if compression != "none":
        writer.set_compression(getattr(rosbags_rosbag1.Writer.CompressionFormat,
                                       compression.upper()))
    # Small chunks: many of them.
    writer.chunk_threshold = 256 * 1024
    with writer:
        conns = {}
        for topic, type_name, obj, ns in msgs:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, type_name, typestore=typestore)
            writer.write(conns[topic], ns, typestore.serialize_ros1(obj, type_name))
    info = json.loads(artuga_ok("log", "info", log, "--json"))
    assert info["format"] == "ros1 bag" and info["indexed"]
    counts = {t["topic"]: t["count"] for t in info["topics"]}
    assert counts["/camera/image_raw"] == 4 and counts["/ouster/points"] == 2
    types = {t["topic"]: t["type"] for t in info["topics"]}
    assert types["/ouster/points"] == "sensor_msgs/PointCloud2"
    check_frames(log, expect, tmp_path)
    want = json.loads(artuga_ok("lidar", "detect", renders["cloud"], "--json"))[0]["detections"]
    assert detections(artuga_ok("lidar", "detect", log, "--topic", "/ouster/points",
                                "--json")) == [want, want]


def write_rosbag2(messages, bag, **storage):
    """The flight as a rosbag2 folder written by `rosbags` (its storage plugin as given)."""
    typestore = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
    T = typestore.types
    _, msgs = ros1_messages(messages)
    with rosbags_rosbag2.Writer(bag, version=9, **storage) as writer:
        conns = {}
        for topic, type_name, obj, ns in msgs:
            # ROS 2's header has no seq: rebuild it.
            h = T["std_msgs/msg/Header"](stamp=obj.header.stamp, frame_id=obj.header.frame_id)
            fields = {k: getattr(obj, k) for k in obj.__dataclass_fields__ if k != "header"}
            if type_name == "sensor_msgs/msg/PointCloud2":
                PF = T["sensor_msgs/msg/PointField"]
                fields["fields"] = [PF(name=f.name, offset=f.offset, datatype=f.datatype,
                                       count=f.count) for f in obj.fields]
            obj2 = T[type_name](header=h, **fields)
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, type_name, typestore=typestore)
            writer.write(conns[topic], ns, typestore.serialize_cdr(obj2, type_name))


def test_rosbag2_mcap_from_rosbags_reads_frames_exactly(flight, tmp_path):
    messages, expect = flight
    bag = tmp_path / "rosbag2"
    write_rosbag2(messages, bag, storage_plugin=rosbags_rosbag2.StoragePlugin.MCAP)
    logs = sorted(bag.glob("*.mcap"))
    assert len(logs) == 1
    check_frames(logs[0], expect, tmp_path)


@pytest.mark.parametrize("plugin", ["SQLITE3", "MCAP"])
def test_a_split_rosbag2_is_read_as_one_log(flight, renders, tmp_path, plugin):
    """A rosbag2 folder whose metadata.yaml lists two storage files (as `ros2 bag record
    --max-bag-size` splits a bag; `rosbags` writes each half, the folder joins them) is one
    log: `log info` sums the counts over the whole duration, the frames and clouds come out
    in time order as from one bag, a window counts from the first file's first message (a
    topic in only one file is read from it), and the detections are the same."""
    messages, expect = flight
    middle = T0 + 2 * PERIOD
    storage = {"storage_plugin": getattr(rosbags_rosbag2.StoragePlugin, plugin)}
    whole = tmp_path / "whole"
    write_rosbag2(messages, whole, **storage)
    split = tmp_path / "split"
    split.mkdir()
    names = []
    for k, part in enumerate([[m for m in messages if m[4] < middle],
                              [m for m in messages if m[4] >= middle]]):
        folder = tmp_path / f"part{k}"
        write_rosbag2(part, folder, **storage)
        (file,) = [f for f in folder.iterdir() if f.suffix in (".db3", ".mcap")]
        names.append(f"split_{k}{file.suffix}")
        file.rename(split / names[-1])
    yaml = (tmp_path / "part0" / "metadata.yaml").read_text().splitlines()
    at = next(i for i, l in enumerate(yaml) if l.strip() == "relative_file_paths:")
    indent = yaml[at + 1][: len(yaml[at + 1]) - len(yaml[at + 1].lstrip())]
    yaml[at + 1:at + 2] = [f"{indent}- {n}" for n in reversed(names)]  # listed out of order
    (split / "metadata.yaml").write_text("\n".join(yaml) + "\n")
    one = json.loads(artuga_ok("log", "info", whole, "--json"))
    info = json.loads(artuga_ok("log", "info", split, "--json"))
    for key in ["start_ns", "end_ns", "duration_s", "messages"]:
        assert info[key] == one[key], key
    assert [(t["topic"], t["type"], t["count"]) for t in info["topics"]] == \
        [(t["topic"], t["type"], t["count"]) for t in one["topics"]]
    check_frames(split, expect, tmp_path / "frames")
    for args in [[], ["--start", "0.15"], ["--start", "0.1", "--end", "0.25"]]:
        lines = [json.loads(l) for l in artuga_ok(
            "detect", split, "--topic", "/camera/image_raw", "--dict", "4x4_50", "--json",
            *args).splitlines()]
        want = [json.loads(l) for l in artuga_ok(
            "detect", whole, "--topic", "/camera/image_raw", "--dict", "4x4_50", "--json",
            *args).splitlines()]
        assert [(l["log_time_ns"], l["detections"]) for l in lines] == \
            [(l["log_time_ns"], l["detections"]) for l in want], args
    assert detections(artuga_ok("lidar", "detect", split, "--topic", "/ouster/points",
                                "--json", "--threads", "2")) == \
        detections(artuga_ok("lidar", "detect", whole, "--topic", "/ouster/points", "--json"))
    missing = subprocess.run([str(artuga_bin()), "detect", str(split), "--topic", "/nope",
                              "--dict", "4x4_50"], capture_output=True, text=True)
    assert missing.returncode == 2 and "/camera/image_raw" in missing.stderr


def test_rosbag2_sqlite3_from_rosbags_reads_frames_and_detections_exactly(flight, renders,
                                                                        tmp_path):
    """rosbag2 in the storage `rosbags` writes by default (sqlite3, .db3), given as the bag
    folder, its metadata.yaml or the .db3 file: the same topics, frames and clouds, and the
    same detections as on the files."""
    messages, expect = flight
    bag = tmp_path / "rosbag2"
    write_rosbag2(messages, bag)
    dbs = sorted(bag.glob("*.db3"))
    assert len(dbs) == 1 and (bag / "metadata.yaml").is_file()
    for given in [bag, bag / "metadata.yaml", dbs[0]]:
        info = json.loads(artuga_ok("log", "info", given, "--json"))
        assert info["format"] == "rosbag2 sqlite3"
        counts = {t["topic"]: t["count"] for t in info["topics"]}
        assert counts["/camera/image_raw"] == 4 and counts["/ouster/points"] == 2
        types = {t["topic"]: t["type"] for t in info["topics"]}
        assert types["/ouster/points"] == "sensor_msgs/msg/PointCloud2"
        assert {t["encoding"] for t in info["topics"]} == {"cdr"}
    check_frames(bag, expect, tmp_path / "folder")
    check_frames(dbs[0], expect, tmp_path / "db3")
    want = json.loads(artuga_ok("lidar", "detect", renders["cloud"], "--json"))[0]["detections"]
    assert detections(artuga_ok("lidar", "detect", bag, "--topic", "/ouster/points",
                                "--json")) == [want, want]
    # A topic that is not there: one line listing those that are, exit 2.
    out = subprocess.run([artuga_bin(), "detect", str(bag), "--topic", "/nope", "--dict",
                          "4x4_50"], capture_output=True, text=True)
    assert out.returncode == 2 and out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1
    assert "'/nope' is not in the log" in out.stderr and "/camera/image_raw" in out.stderr


def test_truncated_flight_processes_its_prefix_and_exits_2(flight, tmp_path):
    messages, _ = flight
    log = tmp_path / "flight.mcap"
    write_mcap(log, messages, "zstd")
    data = log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    r = subprocess.run([str(artuga_bin()), "detect", str(cut), "--topic", "/camera/image_raw",
                        "--dict", "4x4_50", "--json"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stdout.splitlines()
    assert 1 <= len(lines) < 4, "the readable prefix is processed, not the whole flight"
    assert all(json.loads(l)["detections"][0]["id"] == 7 for l in lines)
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "damaged at byte" in err[0], r.stderr


TF_DEF = ("geometry_msgs/TransformStamped[] transforms\n" + SEP
          + "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
          "geometry_msgs/Transform transform\n" + HEADER + SEP
          + "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\n"
          "geometry_msgs/Quaternion rotation\n" + SEP
          + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n" + SEP
          + "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")


def test_fuse_over_a_flight_applies_its_tf_static(flight, renders, tmp_path):
    """`fuse FLIGHT` with the frames linked by /tf_static (camera -> os_sensor, turned 90 deg
    about z and shifted): each LiDAR contribution is the detection of `lidar detect` on the
    rendered scan moved by that transform, and each visual one is `detect`'s tvec (the camera
    frame is the tree's root); to rounding (1e-12 m: a rotation and a sum in f64)."""
    messages, _ = flight
    s = 2 ** -0.5
    tf = {"transforms": [{"header": header(T0, "camera"), "child_frame_id": "os_sensor",
                          "transform": {"translation": {"x": 0.1, "y": -0.2, "z": 0.3},
                                        "rotation": {"x": 0.0, "y": 0.0, "z": s, "w": s}}}]}
    log = tmp_path / "flight.mcap"
    write_mcap(log, [("/tf_static", "tf2_msgs/msg/TFMessage", TF_DEF, tf, T0)] + messages, "zstd")
    track = [json.loads(l) for l in artuga_ok(
        "fuse", log, "--visual-topic", "/camera/image_raw", "--lidar-topic", "/ouster/points",
        "--length", "0.22").splitlines()]
    # The visual camera has the most messages: its 4 stamps are the track's times; the scans
    # (30 and 130 ms) are within the 0.1 s tolerance of the first two.
    assert [t["stamp_ns"] for t in track] == [T0 + i * PERIOD for i in range(4)]
    assert [("lidar" in t["sensors"]) for t in track] == [True, True, False, False]
    centre = np.array(json.loads(artuga_ok("lidar", "detect", renders["cloud"], "--json"))[0]
                      ["detections"][0]["centre"])
    rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    want = rotation @ centre + np.array([0.1, -0.2, 0.3])
    for t in track[:2]:
        assert np.allclose(t["sensors"]["lidar"]["position"], want, atol=1e-12, rtol=0)
        assert t["contributed"] == ["visual", "lidar"]
    poses = json.loads(artuga_ok("detect", *renders["visual"], "--dict", "4x4_50", "--camera",
                                 renders["camera"], "--length", "0.22", "--json"))
    for t, p in zip(track, poses):
        assert t["sensors"]["visual"]["position"] == p["detections"][0]["pose"]["tvec"]
