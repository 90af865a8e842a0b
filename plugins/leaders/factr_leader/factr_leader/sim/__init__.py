"""The simulated FACTR leader (MuJoCo)."""
