"""A small synthetic dataset written with factr's `DatasetWriter`, for tests and the train-step benchmark.

The data is learnable and needs both modalities: the action chunk follows a bright square whose position
tracks the episode phase (vision), and one action dimension switches when a contact torque appears
half-way through the episode (force). Each episode has its own offset and square colour.
"""

from __future__ import annotations

import numpy as np


def write_synthetic_dataset(root, episodes: int = 4, frames: int = 24, image_size: int = 32, action_dim: int = 3,
                            with_effort: bool = True, cameras: tuple[str, ...] = ("front",), fps: float = 10.0,
                            seed: int = 0):
    from factr_api.data import DatasetWriter

    rng = np.random.default_rng(seed)
    features = {f"observation.images.{c}": {"dtype": "image", "shape": [image_size, image_size, 3]} for c in cameras}
    features["observation.state"] = {"dtype": "float32", "shape": [action_dim]}
    features["action"] = {"dtype": "float32", "shape": [action_dim]}
    if with_effort:
        features["observation.effort"] = {"dtype": "float32", "shape": [action_dim], "info": {"unit": "N·m"}}
    writer = DatasetWriter(root, features, fps=fps)
    side = max(4, image_size // 4)
    for e in range(episodes):
        writer.begin_episode("synthetic")
        offset = rng.uniform(-0.3, 0.3)
        for t in range(frames):
            phase = t / max(1, frames - 1)
            img = np.full((image_size, image_size, 3), 20, np.uint8)
            x = int(phase * (image_size - side))
            img[side:2 * side, x:x + side] = (230, 40, (40 + 40 * e) % 256)
            contact = 1.0 if phase > 0.5 else 0.0
            action = np.zeros(action_dim, np.float32)
            action[0] = np.sin(3 * phase) + offset
            action[1 % action_dim] = contact * 0.8 - 0.2
            action[2 % action_dim] += phase * offset
            frame = {f"observation.images.{c}": img for c in cameras}
            frame["observation.state"] = action * 0.9
            frame["action"] = action
            if with_effort:
                effort = np.zeros(action_dim, np.float32)
                effort[0], effort[1 % action_dim] = 5 * contact, -2 * contact
                effort[-1] += 0.1 * t
                frame["observation.effort"] = effort
            writer.add_frame(frame)
        writer.end_episode(success=True)
    return root
