"""Builds one MuJoCo scene: a table, lights, cameras, one or two arms and whatever the task adds.

Conventions: the table top is the plane z = 0; the first arm's base stands at the origin facing +x. With two
arms they stand side by side at y = +0.35 (arm 0, "left") and y = -0.35 (arm 1, "right"), both facing +x.
Arm elements are prefixed ``arm<i>/``. Environment geoms collide with everything; arm geoms collide only with
the environment (no self-collision, no arm-arm collision), which keeps contact detection cheap.
"""

from __future__ import annotations

import numpy as np

from factr_mujoco.layout import TABLE_X, TABLE_Y

TABLE_THICKNESS = 0.04
DEFAULT_BASES = {1: [((0.0, 0.0, 0.0), 0.0)], 2: [((0.0, 0.35, 0.0), 0.0), ((0.0, -0.35, 0.0), 0.0)]}

ENV_CONTYPE, ENV_CONAFFINITY = 1, 1
ARM_CONTYPE, ARM_CONAFFINITY = 2, 1

# Scene cameras: name -> (position, look-at point)
FIXED_CAMERAS = {
    "front": ((1.3, 0.0, 0.75), (0.4, 0.0, 0.1)),
    "top": ((0.5, 0.0, 1.4), (0.5, 0.0, 0.0)),
    "side": ((0.5, -1.1, 0.45), (0.5, 0.0, 0.05)),
}


def look_at_xyaxes(pos, target, up=(0.0, 0.0, 1.0)) -> list[float]:
    """MuJoCo camera `xyaxes` for a camera at `pos` looking at `target` (cameras look along their -z)."""
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, up)
    if np.linalg.norm(x) < 1e-6:  # looking straight down: pick +y as the image's up
        x = np.cross(f, (1.0, 0.0, 0.0))
    x /= np.linalg.norm(x)
    y = np.cross(-f, x)
    return [*x, *y]


def yaw_quat(yaw: float) -> list[float]:
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def wrist_camera_names(n_arms: int) -> dict[str, str]:
    """User-facing wrist camera names -> names in the compiled model."""
    if n_arms == 1:
        return {"wrist": "arm0/wrist"}
    return {"wrist_left": "arm0/wrist", "wrist_right": "arm1/wrist"}


def build_scene(arm_models, bases, physics_dt: float, task=None, variant=None):
    """An MjSpec holding the whole world. `arm_models[i]` is an `ArmModel`, `bases[i]` ((x, y, z), yaw)."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.modelname = "factr_scene"
    spec.option.timestep = physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0  # stiffer friction: grasped and pressed objects slip less
    spec.visual.quality.shadowsize = 0  # shadows off and no multisampling: rendering speed
    spec.visual.quality.offsamples = 0
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 640
    spec.stat.center = [0.45, 0.0, 0.2]
    spec.stat.extent = 1.2

    world = spec.worldbody
    world.add_light(name="key", pos=[0.5, -0.5, 2.0], dir=[0, 0.2, -1], castshadow=False, diffuse=[0.7] * 3)
    world.add_light(name="fill", pos=[1.5, 0.8, 1.5], dir=[-0.6, -0.4, -0.7], castshadow=False, diffuse=[0.3] * 3)
    wood = spec.add_material(name="table_mat", rgba=[0.62, 0.5, 0.38, 1.0])
    cx, cy = sum(TABLE_X) / 2, sum(TABLE_Y) / 2
    hx, hy = (TABLE_X[1] - TABLE_X[0]) / 2, (TABLE_Y[1] - TABLE_Y[0]) / 2
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, TABLE_THICKNESS / 2],
                   pos=[cx, cy, -TABLE_THICKNESS / 2], material=wood.name, friction=[0.8, 0.005, 0.0001],
                   contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY)
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], pos=[0, 0, -0.75],
                   rgba=[0.3, 0.3, 0.33, 1], contype=0, conaffinity=0)
    for name, (pos, target) in FIXED_CAMERAS.items():
        world.add_camera(name=name, pos=list(pos), xyaxes=look_at_xyaxes(pos, target), fovy=50)

    for i, (model, (pos, yaw)) in enumerate(zip(arm_models, bases)):
        _attach_arm(spec, model, i, pos, yaw)

    if task is not None and hasattr(task, "add_to_scene"):
        task.add_to_scene(spec, variant)
    return spec


def _attach_arm(spec, model, index: int, pos, yaw: float) -> None:
    import mujoco

    prefix = f"arm{index}/"
    arm_spec = model.build()
    for g in arm_spec.geoms:
        g.contype, g.conaffinity = ARM_CONTYPE, ARM_CONAFFINITY
    pos = np.asarray(pos, float) - model.mount_back * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    frame = spec.worldbody.add_frame(pos=list(pos), quat=yaw_quat(yaw))
    frame.attach_body(arm_spec.body(model.root_body), prefix, "")
    for j, limit in zip(model.joints, model.torque_limits):
        spec.add_actuator(name=f"{prefix}{j}_motor", target=f"{prefix}{j}",
                          trntype=mujoco.mjtTrn.mjTRN_JOINT, ctrlrange=[-limit, limit], ctrllimited=True)
    for j in model.finger_joints:
        spec.add_actuator(name=f"{prefix}{j}_motor", target=f"{prefix}{j}", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrlrange=[-model.finger_force, model.finger_force], ctrllimited=True)
    spec.add_sensor(name=f"{prefix}wrist_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{prefix}flange")
    spec.add_sensor(name=f"{prefix}wrist_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{prefix}flange")
