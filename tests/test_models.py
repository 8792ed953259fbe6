"""Every shipped MJCF compiles, from the source tree and from an installed (non-editable) wheel."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import mujoco
import pytest

from altruism_mj.errors import ModelError
from altruism_mj.models import all_model_files, model_path
from altruism_mj.robots import SLIDER_INTERFACE, load_robot_spec
from altruism_mj.scene import build_scene

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("path", all_model_files(), ids=lambda p: p.name)
def test_every_model_file_compiles(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nbody >= 1


def test_unknown_robot_and_missing_elements_are_named(tmp_path):
    with pytest.raises(ModelError, match="unknown robot model 'tank'"):
        model_path("robots", "tank")
    bad = tmp_path / "no_motor.xml"
    bad.write_text(
        '<mujoco><worldbody><body name="base"><joint name="slide_x" type="slide"/>'
        '<geom name="g" size="0.1"/></body></worldbody></mujoco>'
    )
    with pytest.raises(ModelError, match=r"robot 'no_motor\.xml' has no actuator named 'force_x'"):
        load_robot_spec(bad, SLIDER_INTERFACE)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body name='base'>")
    with pytest.raises(ModelError, match=r"robot 'broken\.xml' is malformed MJCF"):
        build_scene("hallway", broken, ["sharon", "diana"], SLIDER_INTERFACE)


def test_models_ship_inside_the_wheel(tmp_path):
    wheel_dir, target = tmp_path / "wheel", tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheel_dir), str(ROOT)],
        check=True,
        capture_output=True,
    )
    wheel = next(wheel_dir.glob("altruism_mj-*.whl"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    script = (
        "import altruism_mj.models as m, mujoco;"
        "files = m.all_model_files();"
        f"assert files and all(str(f).startswith({str(target)!r}) for f in files), files;"
        "[mujoco.MjModel.from_xml_path(str(f)) for f in files];"
        "from altruism_mj.games.hallway import build_model, HallwayConfig;"
        "build_model(HallwayConfig());"
        "print(len(files))"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(target)},
    )
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.strip()) == len(all_model_files())
