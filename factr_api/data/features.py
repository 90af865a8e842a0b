"""Feature specs (`{"dtype", "shape", "names", "info"}`) -> parquet column types, and per-episode statistics.

Column types follow what LeRobot's tooling derives from `meta/info.json`: a shape-(1,) feature is a plain value
column, a vector is a fixed-size list, an image is the Hugging Face `Image` struct `{bytes, path}` with PNG bytes.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from factr_api.data.layout import DEFAULT_FEATURES, VALUE_DTYPES
from factr_api.errors import FactrError

IMAGE_STRUCT = pa.struct([("bytes", pa.binary()), ("path", pa.string())])


def normalize_features(features: dict) -> dict:
    """Validate user features and return them in info.json form (lists, not tuples), defaults excluded."""
    out = {}
    for name, spec in features.items():
        if name in DEFAULT_FEATURES:
            raise FactrError(f"feature '{name}' is reserved; the dataset writer fills it")
        dtype = spec.get("dtype")
        shape = [int(s) for s in spec.get("shape", ())]
        if dtype == "image":
            if len(shape) != 3 or shape[2] != 3:
                raise FactrError(f"image feature '{name}' needs shape [height, width, 3], got {shape}")
            names = ["height", "width", "channels"]
        elif dtype in VALUE_DTYPES:
            if len(shape) != 1 or shape[0] < 1:
                raise FactrError(f"feature '{name}' needs a 1-D shape like [7], got {shape}")
            names = list(spec["names"]) if spec.get("names") is not None else None
            if names is not None and len(names) != shape[0]:
                raise FactrError(f"feature '{name}' has {len(names)} names for shape {shape}")
        else:
            raise FactrError(f"feature '{name}' has dtype {dtype!r}; valid: image, {', '.join(VALUE_DTYPES)}")
        out[name] = {"dtype": dtype, "shape": shape, "names": names, "info": dict(spec.get("info") or {})}
    return out


def arrow_type(spec: dict) -> pa.DataType:
    if spec["dtype"] == "image":
        return IMAGE_STRUCT
    value = pa.from_numpy_dtype(np.dtype(spec["dtype"]))
    return value if spec["shape"] == [1] else pa.list_(value, spec["shape"][0])


def arrow_schema(features: dict) -> pa.Schema:
    all_features = {**DEFAULT_FEATURES, **features}
    return pa.schema([(name, arrow_type(spec)) for name, spec in all_features.items()])


def column_to_numpy(column: pa.ChunkedArray, spec: dict) -> np.ndarray:
    """A parquet column back to (T, *shape) numpy; images decoded to uint8 (T, H, W, 3)."""
    if spec["dtype"] == "image":
        from factr_api.data.png import decode_png

        structs = column.combine_chunks()
        blobs = structs.field("bytes").to_pylist()
        h, w, c = spec["shape"]
        out = np.empty((len(blobs), h, w, c), dtype=np.uint8)
        for i, blob in enumerate(blobs):
            out[i] = decode_png(blob)
        return out
    arr = column.combine_chunks()
    if pa.types.is_fixed_size_list(arr.type) or pa.types.is_list(arr.type):
        return np.asarray(arr.flatten().to_numpy(zero_copy_only=False)).reshape(len(arr), -1)
    return np.asarray(arr.to_numpy(zero_copy_only=False)).reshape(len(arr), 1)


# ---- statistics -------------------------------------------------------------------------------------------

STAT_KEYS = ("mean", "std", "min", "max", "count")


def episode_stats(values: np.ndarray, spec: dict) -> dict:
    """Stats of one episode's values (T, *shape). Images: per channel, in [0, 1], like LeRobot (shape (3,))."""
    if spec["dtype"] == "image":
        # Every 4th pixel each way is plenty for a channel mean/std and keeps recording cheap.
        x = values[:, ::4, ::4, :].reshape(-1, 3).astype(np.float64) / 255.0
    else:
        x = values.reshape(values.shape[0], -1).astype(np.float64)
    return {
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
        "min": x.min(axis=0),
        "max": x.max(axis=0),
        "count": np.array([values.shape[0]]),
    }


def aggregate_stats(per_episode: list[dict]) -> dict:
    """Combine episode stats exactly (pooled mean and variance), weighted by frame counts."""
    counts = np.array([float(s["count"][0]) for s in per_episode])
    total = counts.sum()
    means = np.stack([s["mean"] for s in per_episode])
    mean = (means * counts[:, None]).sum(axis=0) / total
    var = (counts[:, None] * (np.stack([s["std"] for s in per_episode]) ** 2 + (means - mean) ** 2)).sum(0) / total
    return {
        "mean": mean,
        "std": np.sqrt(np.maximum(var, 0.0)),
        "min": np.min(np.stack([s["min"] for s in per_episode]), axis=0),
        "max": np.max(np.stack([s["max"] for s in per_episode]), axis=0),
        "count": np.array([int(total)]),
    }


def stats_to_json(stats: dict, spec: dict) -> dict:
    out = {}
    for key, value in stats.items():
        v = np.asarray(value)
        if spec["dtype"] == "image" and key != "count":
            v = v.reshape(3, 1, 1)  # LeRobot keeps image stats broadcastable over (C, H, W)
        out[key] = v.tolist()
    return out


def stats_from_json(stats: dict) -> dict:
    return {key: np.asarray(value, dtype=np.float64 if key != "count" else np.int64) for key, value in stats.items()}
