"""fleet_spawner's launch XML: the fleet's fake bases in one fake_fleet node (roslaunch parses it)."""
from __future__ import annotations

import os
import subprocess

import pytest

roslaunch = pytest.importorskip("roslaunch")

from ommp_ros1.geometry import Pose2D  # noqa: E402
from ommp_ros1.ros.fleet_spawner import fake_fleet_xml, nice_prefix  # noqa: E402
from ommp_ros1.scenario import RobotSpec  # noqa: E402


def _config(xml: str, tmp_path):
    """What roslaunch makes of one launch XML string."""
    (tmp_path / "fake_base.yaml").write_text("sim_rate_hz: 200.0\n", encoding="utf-8")
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load_string(xml, config, verbose=False)
    return config


def test_one_node_serves_every_robot_on_its_namespaced_channel(tmp_path):
    robots = [RobotSpec("r0", Pose2D(1.0, 2.0, 0.5), Pose2D(3.0, 4.0, 0.0)),
              RobotSpec("r1", Pose2D(5.5, 6.0, -1.0), Pose2D(7.0, 8.0, 0.0))]
    xml = fake_fleet_xml(robots, "/fa/", {"can_port": 29611, "model": "tracer"},
                         str(tmp_path / "fake_base.yaml"))
    config = _config(xml, tmp_path)
    [node] = config.nodes
    assert (node.namespace, node.name, node.type) == ("/fa/", "fake_fleet", "fake_fleet")
    params = {k: p.value for k, p in config.params.items()}
    assert params["/fa/fake_fleet/robots"] == [
        {"id": "r0", "channel": "fa_r0", "x": 1.0, "y": 2.0, "yaw": 0.5},
        {"id": "r1", "channel": "fa_r1", "x": 5.5, "y": 6.0, "yaw": -1.0}]
    bus = {k.rsplit("/", 1)[1]: v for k, v in params.items() if k.startswith("/fa/fake_fleet/bus/")}
    assert bus == {"interface": "socketcand", "host": "127.0.0.1", "port": 29611}
    assert params["/fa/fake_fleet/fake_base/model"] == "tracer"
    assert params["/fa/fake_fleet/fake_base/sim_rate_hz"] == 200.0


def test_the_nice_prefix_lowers_the_scheduler_group_too(tmp_path):
    """roslaunch gives each node its own session, i.e. its own autogroup: the prefix must set the
    group's nice, or a niced planner still gets as much CPU as the fake fleet of all the bases."""
    assert nice_prefix(0) == ""
    prefix = nice_prefix(7).split()
    assert prefix[0].endswith("nodes/nice_group") and prefix[1] == "7"
    probe = "import os; print(os.nice(0)); print(open('/proc/self/autogroup').read().split()[-1])"
    out = subprocess.run(["setsid", *prefix, "python3", "-c", probe], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "7"
    if os.path.exists("/proc/self/autogroup"):
        assert out[1] == "7"
