"""pivot: success detector, seeded resets, object variants from YAML, scripted expert."""

import numpy as np
import pydantic
import pytest

from factr_api.errors import ConfigError
from factr_mujoco.configs import MujocoFollowerConfig, PivotConfig
from factr_mujoco.tasks.pivot import PivotTask, lying_frame
from factr_mujoco.tasks.rollout import run_expert_episode
from factr_mujoco.world import MujocoWorld


def make(config=None, arm="panda"):
    task = PivotTask(config or PivotConfig())
    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig(arm=arm))
    return task, world


def run_hold(task, world, seconds):
    t = 0.0
    while t < seconds:
        world.advance(0.01)
        t += 0.01
        task.update(world, world.sim_time)


def test_standing_object_counts_lying_does_not():
    task, world = make()
    task.reset(world, np.random.default_rng(0), task.default_variant())
    run_hold(task, world, 1.0)
    assert not task.success(world) and task.tilt_deg(world) > 85
    half_len, half_thick, _, _ = lying_frame(task.variant)
    s = np.sqrt(0.5)
    # stood on its end next to the fixture, the arm away: success once it has stayed so for 0.5 s
    world.set_object_pose([task.wall_x - half_thick - 0.002, 0.0, half_len + 1e-4], [s, 0.0, s, 0.0])
    assert task.tilt_deg(world) < 1.0
    run_hold(task, world, 0.3)
    assert not task.success(world)  # not yet held long enough
    run_hold(task, world, 0.4)
    assert task.success(world)


def test_standing_but_held_by_the_arm_does_not_count():
    task, world = make()
    task.reset(world, np.random.default_rng(0), task.default_variant())
    half_len, half_thick, _, _ = lying_frame(task.variant)
    s = np.sqrt(0.5)
    tcp = world.data.site_xpos[world.arm(0).tcp_site]
    # stand it right where the fingers are, so the arm touches it
    world.set_object_pose([tcp[0] + 0.02, tcp[1], half_len + 1e-4], [s, 0.0, s, 0.0])
    from factr_mujoco.ik import ArmIK, down_rotation

    q = ArmIK(world, 0).solve(world.arm(0).q(), [tcp[0] + 0.02 - half_thick - 0.008, tcp[1], 2 * half_len - 0.03],
                              down_rotation(0), iters=300)
    world.arm(0).set_q(q)
    run_hold(task, world, 1.0)
    assert world.contact_force_between("object", world.arm(0)) > 0 or task.tilt_deg(world) > 15
    assert not task.success(world)


def test_same_seed_same_episode_other_seed_other_placement():
    task, world = make()
    a = run_expert_episode(world, task, seed=5, max_duration_s=2.0, stop_on_success=False)
    b = run_expert_episode(world, task, seed=5, max_duration_s=2.0, stop_on_success=False)
    np.testing.assert_array_equal(np.array(a.object_trace), np.array(b.object_trace))
    task.reset(world, np.random.default_rng(6), task.default_variant())
    assert not np.allclose(world.object_pose()[0], a.object_trace[0], atol=1e-4)


def test_variants_change_the_simulated_object():
    cfg = PivotConfig(objects={"mine": [{"name": "tiny", "shape": "cylinder", "size": [0.02, 0.05],
                                          "rgba": [0, 1, 0, 1], "mass": 0.5, "friction": 0.4}]})
    task, world = make(cfg)
    v = task.object_set("mine")[0]
    task.reset(world, np.random.default_rng(0), v)
    m = world.model
    g = m.geom("object_geom").id
    assert m.geom_type[g] == 5 and np.allclose(m.geom_size[g][:2], [0.02, 0.05])
    assert m.body_mass[m.body("object").id] == pytest.approx(0.5) and m.geom_friction[g][0] == pytest.approx(0.4)
    assert len(task.object_set("train")) in (1, 2) and 3 <= len(task.object_set("test")) <= 6
    with pytest.raises(ConfigError, match="eval.object_sets"):
        task.object_set("nope")


def test_bad_variants_are_rejected_naming_the_field():
    with pytest.raises(pydantic.ValidationError, match="size"):
        PivotConfig(objects={"x": [{"name": "flat", "size": [0.05, -0.01, 0.02]}]})
    with pytest.raises(pydantic.ValidationError, match=r"objects.x.0.size .*off the table"):
        PivotConfig(object_y=0.85, objects={"x": [{"name": "edge", "size": [0.07, 0.04, 0.02]}]})
    with pytest.raises(pydantic.ValidationError, match=r"objects.x.0.size .*under the arm's base"):
        PivotConfig(wall_x=0.3, objects={"x": [{"name": "long", "size": [0.14, 0.04, 0.02]}]})
    with pytest.raises(pydantic.ValidationError, match=r"objects.x.0.shape"):
        PivotConfig(objects={"x": [{"name": "ball", "shape": "sphere", "size": [0.03]}]})
    with pytest.raises(pydantic.ValidationError, match="takes 2 half-size"):
        PivotConfig(objects={"x": [{"name": "can", "shape": "cylinder", "size": [0.03, 0.05, 0.1]}]})


def test_perturb_knocks_the_object_down():
    task, world = make()
    task.reset(world, np.random.default_rng(0), task.default_variant())
    half_len, half_thick, _, _ = lying_frame(task.variant)
    s = np.sqrt(0.5)
    world.set_object_pose([task.wall_x - half_thick - 0.002, 0.0, half_len], [s, 0.0, s, 0.0])
    run_hold(task, world, 0.7)
    assert task.success(world)
    task.perturb(world, np.random.default_rng(1))
    assert not task.success(world) and task.tilt_deg(world) > 80


@pytest.mark.parametrize("arm", ["panda", "iiwa14"])
def test_expert_stands_the_train_objects_up(arm):
    # 2 seeds per train object here (CI budget); benchmarks/sim.py measures 20 seeded episodes per arm
    task, world = make(arm=arm)
    results = [run_expert_episode(world, task, seed, v).success
               for v in task.object_set("train") for seed in (0, 1)]
    assert sum(results) >= len(results) - (1 if arm == "iiwa14" else 0)
