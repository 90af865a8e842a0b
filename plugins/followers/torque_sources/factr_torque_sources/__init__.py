"""factr plugin: torque sources (tau_ext, gripper_current, wrist_ft)."""
