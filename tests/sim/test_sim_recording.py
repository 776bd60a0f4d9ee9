"""The recording reads back with an independent reader, every topic at its rate; files and
calibration follow docs/recording_format.md; same scenario and seed give the same bytes."""

import hashlib

import numpy as np
import pytest
import yaml

from lviq.sim import load_scenario, simulate

from sim_helpers import read_topics, stamp_ns

RATES = {"/imu/data": 400, "/joint_states": 500, "/velodyne_points": 10, "/stereo/left/image_raw": 15,
         "/stereo/right/image_raw": 15, "/stereo/left/camera_info": 15, "/stereo/right/camera_info": 15}
GROUND_TRUTH = "/ground_truth/pose"  # 200 Hz and at every frame and scan
SLICE = {"duration": 2.0, "still": [0.5, 0.2], "ramp": 0.5}


def test_mcap_reads_back_with_mcap_ros2(smoke_dir):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    stamps: dict = {}
    with open(smoke_dir / "recording.mcap", "rb") as f:
        for _, channel, message, ros_msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            h = ros_msg.header
            assert h.stamp.sec * 1_000_000_000 + h.stamp.nanosec == message.log_time
            stamps.setdefault(channel.topic, []).append(message.log_time)
    assert set(stamps) == set(RATES) | {GROUND_TRUTH}
    for topic, rate in RATES.items():
        t = np.array(stamps[topic]) * 1e-9
        assert np.all(np.diff(t) > 0), topic
        assert np.allclose(np.diff(t), 1.0 / rate, atol=1e-6), topic
        assert abs(len(t) - rate * 10.0) <= 1, (topic, len(t))
    # The ground truth: its 200 Hz grid and the instant of every image and scan, each once, in order.
    truth = np.array(stamps[GROUND_TRUTH])
    assert np.all(np.diff(truth) > 0)
    grid = stamps["/imu/data"][::2]  # the IMU's 400 Hz clock, every other sample
    frames = stamps["/stereo/left/image_raw"]
    assert set(truth) == set(grid) | set(frames) | set(stamps["/velodyne_points"])
    assert len(set(frames) - set(grid)) > len(frames) / 2  # most 15 Hz frames lie between 200 Hz samples


def test_messages_follow_the_format(smoke_dir):
    msgs = read_topics(smoke_dir / "recording.mcap", ["/imu/data", "/joint_states", "/stereo/left/image_raw",
                                                       "/stereo/left/camera_info", "/ground_truth/pose"])
    imu = msgs["/imu/data"][0][1]
    assert imu.header.frame_id == "imu_link"
    js = msgs["/joint_states"][0][1]
    assert len(js.name) == 12 and js.name[0] == "FR_hip_joint" and len(js.position) == len(js.velocity) == 12
    img = msgs["/stereo/left/image_raw"][0][1]
    assert (img.encoding, img.width, img.height) == ("mono8", 640, 480)
    info = msgs["/stereo/left/camera_info"][0][1]
    assert info.distortion_model == "plumb_bob" and len(info.d) == 5
    assert msgs["/ground_truth/pose"][0][1].header.frame_id == "world"
    cal = yaml.safe_load((smoke_dir / "calibration.yaml").read_text())
    for key in ("robot", "imu", "joints", "lidar", "cameras"):
        assert key in cal
    assert np.array(cal["lidar"]["T_imu_lidar"]).shape == (4, 4)
    assert set(cal["cameras"]) == {"cam0", "cam1"}
    T01 = np.linalg.inv(np.array(cal["cameras"]["cam0"]["T_imu_cam"])) @ np.array(cal["cameras"]["cam1"]["T_imu_cam"])
    assert np.allclose(T01[:3, 3], [0.1, 0, 0], atol=1e-9)  # cam1 sits 0.1 m along cam0's x
    gt = np.loadtxt(smoke_dir / "groundtruth.tum")
    truth = read_topics(smoke_dir / "recording.mcap", [GROUND_TRUTH])[GROUND_TRUTH]
    assert gt.shape == (len(truth), 8) and len(truth) > 2000  # the topic's poses: 200 Hz and the frames'
    assert np.allclose(gt[:, 0] - gt[0, 0], (np.array([stamp_ns(m) for _, m in truth]) - stamp_ns(truth[0][1])) * 1e-9,
                       atol=1e-6)
    assert load_scenario(smoke_dir / "scenario.yaml").seed == 1


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_same_scenario_same_bytes(tmp_path):
    sc = load_scenario("smoke", SLICE)
    a = simulate(sc, tmp_path / "a", workers=1)
    b = simulate(sc, tmp_path / "b", workers=2)
    for name in ("recording.mcap", "groundtruth.tum", "calibration.yaml", "scenario.yaml"):
        assert _sha(a / name) == _sha(b / name), name
    c = simulate(load_scenario("smoke", {**SLICE, "seed": 2}), tmp_path / "c", workers=1)
    assert _sha(a / "recording.mcap") != _sha(c / "recording.mcap")


def test_newer_options_same_bytes_and_older_scenarios_unchanged(tmp_path):
    options = {**SLICE, "cameras": {"enabled": False}, "lidar": {"model": "mid360"}, "joints": {"effort": True},
               "world": {"incline": {"start": 0.5, "plateau": 1.0}}}
    a = simulate(load_scenario("smoke", options), tmp_path / "a", workers=1)
    b = simulate(load_scenario("smoke", options), tmp_path / "b", workers=2)
    assert _sha(a / "recording.mcap") == _sha(b / "recording.mcap")
    # Options at their defaults stay out of scenario.yaml, so older recordings still match theirs.
    plain = load_scenario("smoke").model_dump()
    assert "incline" not in plain["world"] and "effort" not in plain["joints"]
    assert load_scenario(yaml.safe_load((a / "scenario.yaml").read_text())).joints.effort


def test_ros1_bag_reads_back_with_rosbags(tmp_path):
    out = simulate(load_scenario("smoke", SLICE), tmp_path, fmt="bag1", workers=1)
    msgs = read_topics(out / "recording.bag")
    assert set(msgs) == set(RATES) | {GROUND_TRUTH}
    for topic, rate in RATES.items():
        t = np.array([stamp_ns(m) for _, m in msgs[topic]]) * 1e-9
        assert abs(len(t) - rate * 2.0) <= 1, topic
    for topic in msgs:
        assert [m.header.seq for _, m in msgs[topic][:3]] == [0, 1, 2]


def test_ouster_layout(tmp_path):
    out = simulate(load_scenario("smoke", {**SLICE, "lidar": {"model": "ouster16"}, "cameras": {"enabled": False}}),
                   tmp_path, workers=1)
    cloud = read_topics(out / "recording.mcap", ["/velodyne_points"])["/velodyne_points"][3][1]
    fields = {f.name: (f.offset, f.datatype) for f in cloud.fields}
    assert fields["t"][1] == 6  # uint32 ns
    t = np.frombuffer(cloud.data.tobytes(), np.uint8).reshape(-1, cloud.point_step)[:, fields["t"][0]:fields["t"][0] + 4]
    t = t.copy().view("<u4")[:, 0]
    assert t.max() < 100_000_000 and t.max() > 90_000_000


@pytest.mark.parametrize("bad", ["no_such_scenario", {"duration": -1}])
def test_bad_scenarios_are_reported(bad, tmp_path):
    from lviq.sim import ScenarioError

    with pytest.raises(ScenarioError):
        simulate(bad, tmp_path)
