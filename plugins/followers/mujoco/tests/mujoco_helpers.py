"""Small builders shared by the tests."""

import numpy as np

from factr_mujoco.configs import MujocoFollowerConfig, TauExtSensorConfig
from factr_mujoco.follower import MujocoFollower
from factr_mujoco.ik import ArmIK, down_rotation

EXACT = TauExtSensorConfig(bias_std=0.0, noise_std=0.0, lowpass_hz=0.0)


def follower(arm="panda", **kw):
    f = MujocoFollower(MujocoFollowerConfig(arm=arm, **kw))
    f.connect()
    return f


def settle(world, seconds):
    for _ in range(int(round(seconds / world.physics_dt))):
        world.step()


def q_for(f, pos, yaw=0.0):
    return ArmIK(f.world, f.arm_index).solve(f.read().q, pos, down_rotation(yaw), iters=300)


def arm_contacts(world, arm):
    """(total force on the arm, force-weighted centroid of the contact points), from MuJoCo's contacts."""
    import mujoco

    m, d = world.model, world.data
    total, centroid, weight, wrench = np.zeros(3), np.zeros(3), 0.0, np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if (b1 in arm.bodies) == (b2 in arm.bodies):
            continue
        mujoco.mj_contactForce(m, d, i, wrench)
        f = c.frame.reshape(3, 3).T @ wrench[:3]
        f = f if b2 in arm.bodies else -f
        total += f
        centroid += c.pos * np.linalg.norm(f)
        weight += np.linalg.norm(f)
    return total, centroid / max(weight, 1e-12)


def follower_holding_a_can(arm="panda"):
    """A follower in the pivot scene with its open fingers around an upright can (r = 2 cm) on the table."""
    from factr_api.interfaces import BuildContext
    from factr_mujoco.configs import PivotConfig
    from factr_mujoco.tasks.pivot import PivotTask

    task = PivotTask(PivotConfig(objects={"grip": [{"name": "can", "shape": "cylinder", "size": [0.02, 0.04],
                                                     "mass": 0.1}]}))
    ctx = BuildContext(task=task)
    f = MujocoFollower.from_config(MujocoFollowerConfig(arm=arm), ctx)
    world = f.world
    task.reset(world, np.random.default_rng(0), task.object_set("grip")[0])
    world.set_object_pose([0.45, 0.0, 0.04], [1, 0, 0, 0])
    q = q_for(f, [0.45, 0.0, 0.05])
    world.arm(0).set_q(q)
    f.command(q, gripper=0.0)
    return f
