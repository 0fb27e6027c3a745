"""``uav-mpc launch`` comes from the ROS side through the entry point group uav_mpc.commands;
without it the command says what is missing instead of failing on an import."""

from importlib.metadata import entry_points

from uav_mpc import cli


def test_the_bringup_registers_launch_through_the_entry_point_group():
    (ep,) = [e for e in entry_points(group=cli.PLUGIN_GROUP) if e.name == "launch"]
    assert ep.value == "uav_mpc_bringup.command:register"
    assert "launch" in cli.build_parser().format_help()


def test_without_the_ros_side_launch_exits_2_naming_the_missing_package(monkeypatch, capsys):
    monkeypatch.setattr(cli, "entry_points", lambda group: [])  # as on a machine without ROS
    assert cli.main(["launch", "scenarios/thesis-7.1.yaml", "--mode", "minmax"]) == 2
    err = capsys.readouterr().err
    assert "uav-mpc launch: error:" in err
    assert "needs uav_mpc_bringup" in err and "not installed" in err
