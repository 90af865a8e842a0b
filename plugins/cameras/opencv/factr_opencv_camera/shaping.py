"""From the device's frame to the configured output: stereo eye, crop, resize, BGR -> RGB."""

from __future__ import annotations

from typing import Optional

import numpy as np

from factr_api.errors import DeviceError


def take_eye(image: np.ndarray, eye: Optional[str]) -> np.ndarray:
    """One half of a side-by-side stereo frame (a ZED's UVC stream: left eye on the left)."""
    if eye is None:
        return image
    half = image.shape[1] // 2
    return image[:, :half] if eye == "left" else image[:, half : 2 * half]


def crop(image: np.ndarray, box, camera: str) -> np.ndarray:
    if box is None:
        return image
    h, w = image.shape[:2]
    if box.x + box.width > w or box.y + box.height > h:
        raise DeviceError(
            f"camera '{camera}': crop {box.width}x{box.height} at ({box.x}, {box.y}) does not fit the "
            f"{w}x{h} frame; valid: x + width <= {w}, y + height <= {h}")
    return image[box.y : box.y + box.height, box.x : box.x + box.width]


def shape_frame(image: np.ndarray, config, bgr: bool = True) -> np.ndarray:
    """The configured RGB uint8 (height, width, 3) output for one captured frame."""
    import cv2

    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    image = take_eye(image, getattr(config, "stereo_eye", None))
    image = crop(image, getattr(config, "crop", None), config.name)
    h, w = image.shape[:2]
    if (w, h) != (config.width, config.height):
        # INTER_AREA when shrinking (no aliasing), linear when enlarging
        shrink = w > config.width or h > config.height
        image = cv2.resize(image, (config.width, config.height),
                           interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    if bgr:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    return np.ascontiguousarray(image, dtype=np.uint8)
