"""The core's conformance suites for both deformable tasks and the plugin's registration."""

from factr_api.testing.conformance import RegistrationConformance
from factr_mujoco.testing import MujocoTaskConformance
from factr_mujoco_deformable import plugin
from factr_mujoco_deformable.configs import FruitPickPlaceConfig, RollingDoughConfig


class TestFruitPickPlaceConformance(MujocoTaskConformance):
    def make_task(self):
        from factr_mujoco_deformable.fruit import FruitPickPlaceTask

        return FruitPickPlaceTask(FruitPickPlaceConfig())


class TestRollingDoughConformance(MujocoTaskConformance):
    def make_task(self):
        from factr_mujoco_deformable.dough import RollingDoughTask

        return RollingDoughTask(RollingDoughConfig())


class TestRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("task", "fruit_pick_place"), ("task", "rolling_dough")}


def test_registration_is_lazy():
    import subprocess
    import sys

    code = ("import sys; import factr_mujoco_deformable.plugin; "
            "bad = [m for m in ('mujoco', 'torch', 'scipy') if m in sys.modules]; print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "", f"the entry-point module imported {out}"


def test_builds_through_the_runtime_from_a_yaml_job(tmp_path):
    from factr_api.config.compose import load_job
    from factr_api.plugins import make_plugin_manager
    from factr_api.runtime.build import build_rig
    from factr_mujoco_deformable import soft_body

    job_file = tmp_path / "job.yaml"
    job_file.write_text(
        "job: teleop\nseed: 3\noutput_dir: " + str(tmp_path / "out") + "\n"
        "task: {type: rolling_dough, roll_s: 6.0, objects: {mine: [{name: bun, shape: cylinder, "
        "size: [0.028, 0.05], rgba: [0.9, 0.7, 0.5, 1], mass: 0.12, young: 2.5e4}]}}\n"
        "arms:\n  - name: main\n    follower: {type: mujoco, arm: iiwa14}\n")
    registry = make_plugin_manager().registry
    rig = build_rig(load_job(job_file, registry), registry, with_leaders=False, with_cameras=False)
    try:
        assert type(rig.task).__name__ == "RollingDoughTask" and rig.task.config.roll_s == 6.0
        world = rig.arms[0].follower.sim_world
        world.reset(3, rig.task.object_set("mine")[0])
        assert world.model.nflex == 1 and soft_body.skin_young(world) == 2.5e4
        assert world.arm(0).model.name == "iiwa14"
        assert abs(world.object_pose()[0][2] - 0.028) < 0.003  # lying on the table
    finally:
        rig.close()
