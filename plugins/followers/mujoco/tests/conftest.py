import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering without a display (Mesa on CPU machines)
sys.path.insert(0, os.path.dirname(__file__))  # mujoco_helpers
