"""What one dataset frame holds, for a given rig: the feature specs and the values taken from a tick.

Layout (bimanual: arms concatenated in config order): `observation.state` follower joints (rad);
`observation.effort` external joint torque (N·m, from the arm's first torque source, else the follower's
tau_ext); `observation.gripper` follower gripper positions (0 open..1 closed) when the followers have grippers;
`action` the leader's commanded joint targets with the grippers last; `action.sent` the same after safety
and the collision filter; `observation.images.<camera>`.
"""

from __future__ import annotations

import numpy as np


def _names(rig, suffix_fn) -> list[str]:
    out = []
    for arm in rig.arms:
        out += [f"{arm.name}.{suffix_fn(j)}" for j in arm.follower.joint_names]
    return out


def has_gripper(rig) -> bool:
    return all(arm.follower.has_gripper for arm in rig.arms)


def effort_source(arm) -> str:
    if arm.torque_sources:
        src = arm.torque_sources[0]
        return f"torque_source:{src.type_name or type(src).__name__}"
    return f"follower:{arm.follower.type_name or type(arm.follower).__name__}.tau_ext"


def frame_features(rig) -> dict:
    joints = _names(rig, lambda j: j)
    grip_names = [f"{arm.name}.gripper" for arm in rig.arms] if has_gripper(rig) else []
    action_names = joints + grip_names
    features = {
        "observation.state": {"dtype": "float32", "shape": [len(joints)], "names": joints,
                              "info": {"unit": "rad", "what": "follower joint positions"}},
        "observation.effort": {"dtype": "float32", "shape": [len(joints)], "names": joints,
                               "info": {"unit": "N·m", "what": "external joint torque",
                                        "source": [effort_source(arm) for arm in rig.arms]}},
        "action": {"dtype": "float32", "shape": [len(action_names)], "names": action_names,
                   "info": {"unit": "rad; gripper 0 open..1 closed", "what": "leader's commanded joint targets"}},
        "action.sent": {"dtype": "float32", "shape": [len(action_names)], "names": action_names,
                        "info": {"unit": "rad; gripper 0 open..1 closed",
                                 "what": "follower targets actually sent after safety and collision filtering"}},
    }
    if grip_names:
        features["observation.gripper"] = {"dtype": "float32", "shape": [len(grip_names)], "names": grip_names,
                                           "info": {"unit": "0 open..1 closed", "what": "follower gripper"}}
    for cam in rig.cameras:
        features[f"observation.images.{cam.name}"] = {
            "dtype": "image", "shape": [cam.height, cam.width, 3], "names": ["height", "width", "channels"],
            "info": {"encoding": "png", "camera": type(cam).type_name or type(cam).__name__},
        }
    return features


def frame_values(rig, ticks, images: dict) -> dict:
    """One frame from the latest `ArmTick` of every arm and the camera images (name -> RGB array)."""
    state, effort, grip, req, req_g, sent, sent_g = [], [], [], [], [], [], []
    for arm, tick in zip(rig.arms, ticks):
        dof = arm.follower.dof
        f = tick.follower
        state.append(f.q)
        if tick.torque is not None:
            effort.append(np.asarray(tick.torque.tau).reshape(-1)[:dof])
        else:
            effort.append(f.tau_ext if f.tau_ext is not None else np.zeros(dof))
        grip.append(f.gripper if f.gripper is not None else 0.0)
        req.append(tick.requested if tick.requested is not None else f.q)
        sent.append(tick.sent if tick.sent is not None else f.q)
        req_g.append(tick.requested_gripper if tick.requested_gripper is not None else 0.0)
        sent_g.append(tick.sent_gripper if tick.sent_gripper is not None else req_g[-1])
    values = {
        "observation.state": np.concatenate(state),
        "observation.effort": np.concatenate(effort),
    }
    if has_gripper(rig):
        values["observation.gripper"] = np.asarray(grip)
        values["action"] = np.concatenate(req + [np.asarray(req_g)])
        values["action.sent"] = np.concatenate(sent + [np.asarray(sent_g)])
    else:
        values["action"] = np.concatenate(req)
        values["action.sent"] = np.concatenate(sent)
    for name, image in images.items():
        values[f"observation.images.{name}"] = image
    return values
