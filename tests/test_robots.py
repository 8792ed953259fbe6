"""Robot drivers: commanded heading and speed are tracked by the physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from altruism_mj.errors import ModelError
from altruism_mj.physics import BatchedSim
from altruism_mj.robots import DIFF_DRIVE_INTERFACE, DiffDriveDriver, load_robot_spec
from tests.conftest import ROOT

FLOOR = """<mujoco><option timestep="0.002"/><worldbody>
<geom name="floor" type="plane" size="20 20 0.1" contype="0" conaffinity="2"/>
<site name="spawn_a" pos="0 0 0"/><site name="spawn_b" pos="0 3 0"/></worldbody></mujoco>"""


def test_diff_drive_tracks_heading_and_speed_through_wheel_contact():
    spec = mujoco.MjSpec.from_string(FLOOR)
    for agent in ("a", "b"):
        robot = load_robot_spec("diff_drive", DIFF_DRIVE_INTERFACE)
        spec.site(f"spawn_{agent}").attach_body(robot.body("base"), f"{agent}/", "")
    model = spec.compile()
    sim = BatchedSim(model, n_envs=3, substeps=50)  # 0.1 s per control step
    driver = DiffDriveDriver(sim, ["a", "b"])
    assert abs(driver.track - 0.24) < 1e-9 and abs(driver.wheel_radius - 0.05) < 1e-9
    heading = np.array([[0.0, np.pi / 2], [np.pi, -np.pi / 2], [np.pi / 4, 0.0]])
    speed = np.array([[1.0, 1.0], [0.5, 1.0], [1.0, 0.0]])
    start = driver.xy().copy()
    for _ in range(60):  # 6 s
        driver.apply(heading, speed)
        sim.step()
    moved = driver.xy() - start
    direction = np.arctan2(moved[..., 1], moved[..., 0])
    going = speed > 0
    np.testing.assert_allclose(np.angle(np.exp(1j * (driver.yaw() - heading)))[going], 0, atol=0.1)
    np.testing.assert_allclose(np.angle(np.exp(1j * (direction - heading)))[going], 0, atol=0.15)
    distance = np.linalg.norm(moved, axis=-1)
    assert (distance[going] > 0.6 * 6 * speed[going]).all()  # it really drives, wheels on floor
    assert distance[~going].max() < 0.05  # a robot told to stop stays put


def test_stag_hunt_runs_with_the_diff_drive_robot():
    """The same game and scripted policies, with wheels on the floor instead of slides."""
    from altruism_mj.games.stag_hunt import (
        StagHuntBatch,
        StagHuntConfig,
        all_stag,
        build_model,
        follow,
        nearest_two_hunt,
    )
    from altruism_mj.games.stag_hunt.testset import stag_hunt_tests
    from altruism_mj.play import play

    config = StagHuntConfig(robot="diff_drive", timestep=0.002, control_period=0.1)
    model = build_model(config)
    assert model.njnt == 3 * 3  # a free joint and two wheel hinges per robot
    starts = stag_hunt_tests()
    altruist = follow(config, nearest_two_hunt(config, starts))
    assert play(StagHuntBatch, config, starts, altruist).success.mean() >= 0.8
    selfish = follow(config, all_stag(config, starts))
    assert play(StagHuntBatch, config, starts, selfish).success.mean() == 0.0


def test_wheeled_robot_refuses_a_coarse_timestep():
    from altruism_mj.errors import ConfigError
    from altruism_mj.games.stag_hunt import StagHuntConfig, build_model

    with pytest.raises(ConfigError, match=r"robot 'diff_drive' needs game\.timestep <= 0\.002"):
        build_model(StagHuntConfig(robot="diff_drive"))


def _time_to_goal(robot: str, goal: np.ndarray, speed: float = 1.0) -> float:
    """Seconds a robot needs to come within 0.1 m of ``goal``, steered straight at it by its
    driver every 0.1 s (the stag hunt's control period), on the same floor at 2 ms steps."""
    from altruism_mj.robots import planar_robot
    from altruism_mj.scene import build_scene

    interface, driver_class = planar_robot(robot, 0.002)
    model = build_scene("stag_field", robot, ["nora"], interface, timestep=0.002)
    sim = BatchedSim(model, n_envs=1, substeps=50)
    driver = driver_class(sim, ["nora"])
    start = driver.xy()[0, 0].copy()
    for step in range(1, 200):  # at most 20 s
        delta = start + goal - driver.xy()[0, 0]
        if np.hypot(*delta) < 0.1:
            return (step - 1) * 0.1
        heading = np.arctan2(delta[1], delta[0]).reshape(1, 1)
        driver.apply(heading, np.full((1, 1), speed))
        sim.step()
    return np.inf


def test_diff_drive_reaches_a_goal_5_m_away_within_the_point_mass_time_plus_half():
    """Straight ahead and behind: the wheeled robot must turn on the spot first."""
    for goal in (np.array([5.0, 0.0]), np.array([0.0, 5.0]), np.array([-3.0, -4.0])):
        point_mass = _time_to_goal("point_mass", goal)
        wheeled = _time_to_goal("diff_drive", goal)
        assert 4.5 <= point_mass <= 6.5  # 5 m at 1 m/s, plus the servos' lag
        assert wheeled <= 1.5 * point_mass, (goal, wheeled, point_mass)


def test_a_registered_robot_kind_drives_the_stag_hunt_and_the_room(tmp_path):
    """A user's robot with its own element names and driver, registered from outside."""
    from altruism_mj import robots
    from altruism_mj.games import room
    from altruism_mj.games.room.testset import room_tests
    from altruism_mj.games.stag_hunt import (
        StagHuntBatch,
        StagHuntConfig,
        follow,
        nearest_two_hunt,
    )
    from altruism_mj.games.stag_hunt.testset import stag_hunt_tests
    from altruism_mj.play import play

    source = (ROOT / "models" / "robots" / "point_mass.xml").read_text()
    renames = {"slide_x": "px", "slide_y": "py", '"yaw"': '"heading"'}
    renames |= {"vel_x": "drive_x", "vel_y": "drive_y", '"turn"': '"steer"'}
    for old, new in renames.items():
        source = source.replace(old, new)
    path = tmp_path / "renamed.xml"
    path.write_text(source)
    interface = robots.RobotInterface(
        joints=("px", "py", "heading"), actuators=("drive_x", "drive_y", "steer")
    )

    class RenamedDriver(robots.PlanarDriver):
        def __init__(self, sim, agents, interface=interface):
            super().__init__(sim, agents, interface)

    with pytest.raises(ModelError, match="has no joint named 'slide_x'"):
        robots.planar_robot(path)  # unknown until registered
    robots.register_planar_robot(interface, RenamedDriver)
    try:
        assert robots.planar_robot(path) == (interface, RenamedDriver)
        config = StagHuntConfig(robot=str(path))
        starts = stag_hunt_tests()
        altruist = follow(config, nearest_two_hunt(config, starts))
        passed = play(StagHuntBatch, config, starts, altruist)
        assert passed.success.mean() == 1.0  # as the point mass it copies
        room_config = room.RoomConfig(robot=str(path))
        kind = play(room.RoomBatch, room_config, room_tests()[:6], room.polite(1.0))
        assert kind.success.all()  # the room finds its one collision sphere as well
    finally:
        robots.PLANAR_ROBOTS.remove((interface, RenamedDriver))
    with pytest.raises(TypeError, match="lacks"):
        robots.register_planar_robot(interface, object)
