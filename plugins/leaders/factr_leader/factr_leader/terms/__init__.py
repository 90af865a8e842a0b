"""The FACTR leader control law, one torque term per module (paper eqs. 1-3 and appendix)."""
