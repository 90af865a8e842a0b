import os
import sys
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, os.path.dirname(__file__))  # soft_helpers
# MjSpec.attach warns about empty prefixes of the arms' attach in factr_mujoco's scene; not ours to fix here
warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
