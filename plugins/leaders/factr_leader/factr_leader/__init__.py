"""The FACTR leader: its control law as torque terms, its rigid-body model, and its MuJoCo simulation.

Heavy parts (pinocchio, MuJoCo) live in submodules and are imported only when used.
"""
