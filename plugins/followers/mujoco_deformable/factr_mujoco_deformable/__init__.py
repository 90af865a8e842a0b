"""Deformable-object MuJoCo tasks for factr (fruit_pick_place, rolling_dough), built on factr_mujoco."""
