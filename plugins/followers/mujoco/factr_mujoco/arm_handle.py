"""One arm inside the compiled world: its ids in the MuJoCo model and its controller, gripper and sensor."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from factr_mujoco.arms import ArmModel
from factr_mujoco.controller import GripperDrive, JointImpedance
from factr_mujoco.sensing import TorqueSensorModel


@dataclass
class ArmHandle:
    """Everything about one arm in the compiled world."""

    index: int
    model: ArmModel
    config: object
    prefix: str
    world: object  # the MujocoWorld
    qpos: np.ndarray = None  # qpos addresses of the 7 joints
    dofs: np.ndarray = None  # dof addresses of the 7 joints
    finger_qpos: np.ndarray = None
    finger_dofs: np.ndarray = None
    actuators: np.ndarray = None
    finger_actuators: np.ndarray = None
    tcp_site: int = -1
    flange_site: int = -1
    hand_body: int = -1
    bodies: set = field(default_factory=set)
    force_sensor_adr: int = -1
    torque_sensor_adr: int = -1
    controller: JointImpedance = None
    gripper: GripperDrive = None
    sensor: TorqueSensorModel = None
    tau_contact: np.ndarray = None  # true contact torque of the last control tick, N·m

    def q(self) -> np.ndarray:
        return self.world.data.qpos[self.qpos].copy()

    def dq(self) -> np.ndarray:
        return self.world.data.qvel[self.dofs].copy()

    def set_q(self, q, hold: bool = True) -> None:
        """Teleport the joints to `q` (zero velocity); with `hold`, the controller holds there."""
        import mujoco

        d = self.world.data
        d.qpos[self.qpos] = q
        d.qvel[self.dofs] = 0.0
        if hold:
            self.controller.reset(np.asarray(q, float))
        mujoco.mj_forward(self.world.model, d)
        self.world.state_version += 1

    def start_q(self) -> np.ndarray:
        if self.config is not None and getattr(self.config, "initial_q", None) is not None:
            return np.array(self.config.initial_q, float)
        task = self.world.task
        if task is not None and hasattr(task, "arm_start_q"):
            q = task.arm_start_q(self.index, self.model.name)
            if q is not None:
                return np.asarray(q, float)
        return self.model.home.copy()


def bind_arm(world, index: int, model: ArmModel, config, control_dt: float) -> ArmHandle:
    """Look up the arm's ids in the compiled model and make its controller, gripper drive and sensor model."""
    m = world.model
    p = f"arm{index}/"
    jid = [m.joint(p + j).id for j in model.joints]
    fid = [m.joint(p + j).id for j in model.finger_joints]
    root = m.body(p + model.root_body).id
    bodies = {b for b in range(m.nbody) if _descends(m, b, root)}
    kp = np.array(config.stiffness, float) if config is not None and config.stiffness else model.stiffness
    kd = np.array(config.damping, float) if config is not None and config.damping else model.damping
    sensor_cfg = config.tau_ext if config is not None else None
    sensor = TorqueSensorModel(
        model.dof, control_dt,
        bias_std=sensor_cfg.bias_std if sensor_cfg else 0.2, noise_std=sensor_cfg.noise_std if sensor_cfg else 0.05,
        lowpass_hz=sensor_cfg.lowpass_hz if sensor_cfg else 50.0, bias=sensor_cfg.bias if sensor_cfg else None)
    force = config.gripper_force if config is not None and config.gripper_force else model.finger_force
    return ArmHandle(
        index=index, model=model, config=config, prefix=p, world=world,
        qpos=np.array([m.jnt_qposadr[j] for j in jid]), dofs=np.array([m.jnt_dofadr[j] for j in jid]),
        finger_qpos=np.array([m.jnt_qposadr[j] for j in fid]),
        finger_dofs=np.array([m.jnt_dofadr[j] for j in fid]),
        actuators=np.array([m.actuator(f"{p}{j}_motor").id for j in model.joints]),
        finger_actuators=np.array([m.actuator(f"{p}{j}_motor").id for j in model.finger_joints]),
        tcp_site=m.site(p + "tcp").id, flange_site=m.site(p + "flange").id,
        hand_body=m.body(p + model.hand_body).id, bodies=bodies,
        force_sensor_adr=m.sensor_adr[m.sensor(p + "wrist_force").id],
        torque_sensor_adr=m.sensor_adr[m.sensor(p + "wrist_torque").id],
        controller=JointImpedance(kp, kd, model.velocity_limits, model.torque_limits, control_dt),
        gripper=GripperDrive(model.finger_open, force, control_dt=control_dt), sensor=sensor,
        tau_contact=np.zeros(model.dof),
    )


def _descends(model, body: int, root: int) -> bool:
    while body != 0:
        if body == root:
            return True
        body = model.body_parentid[body]
    return root == 0
