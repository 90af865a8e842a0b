"""The rows of `meta/episodes/…parquet`: one per committed episode, with a fixed schema across files (LeRobot
loads all episode files as one table), per-episode stats flattened as `stats/<feature>/<stat>` columns."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from factr_api.data.features import STAT_KEYS
from factr_api.data.layout import CHUNKS_SIZE, chunk_and_file

# Columns beyond LeRobot's required ones that factr fills for every episode (null when unknown).
KNOWN_EXTRAS = {"success": pa.bool_(), "object": pa.string(), "seed": pa.int64(), "duration_s": pa.float64()}


def episodes_schema(features: dict) -> pa.Schema:
    fields = [
        ("episode_index", pa.int64()),
        ("tasks", pa.list_(pa.string())),
        ("length", pa.int64()),
        ("data/chunk_index", pa.int64()),
        ("data/file_index", pa.int64()),
        ("dataset_from_index", pa.int64()),
        ("dataset_to_index", pa.int64()),
        ("meta/episodes/chunk_index", pa.int64()),
        ("meta/episodes/file_index", pa.int64()),
        *KNOWN_EXTRAS.items(),
        ("extras", pa.string()),  # JSON object of any other per-episode values the recorder attached
    ]
    for name in features:
        for key in STAT_KEYS:
            fields.append((f"stats/{name}/{key}", pa.list_(pa.int64() if key == "count" else pa.float64())))
    return pa.schema(fields)


def make_row(index: int, tasks: list[str], length: int, from_index: int, stats: dict, extras: dict) -> dict:
    chunk, file = chunk_and_file(index)
    row = {
        "episode_index": index,
        "tasks": tasks,
        "length": length,
        "data/chunk_index": chunk,
        "data/file_index": file,
        "dataset_from_index": from_index,
        "dataset_to_index": from_index + length,
        "meta/episodes/chunk_index": chunk,
        "meta/episodes/file_index": 0,
    }
    other = {}
    for key, value in extras.items():
        if key in KNOWN_EXTRAS:
            row[key] = value
        else:
            other[key] = value
    for key in KNOWN_EXTRAS:
        row.setdefault(key, None)
    row["extras"] = json.dumps(other, default=_jsonable) if other else None
    for name, st in stats.items():
        for key in STAT_KEYS:
            row[f"stats/{name}/{key}"] = np.asarray(st[key]).ravel().tolist()
    return row


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def rows_table(rows: list[dict], features: dict) -> pa.Table:
    return pa.Table.from_pylist(rows, schema=episodes_schema(features))


def read_rows(meta_root: Path) -> list[dict]:
    """All committed episode rows, in episode order, from every `meta/episodes/chunk-*/file-*.parquet`."""
    rows = []
    for path in sorted(meta_root.glob("chunk-*/file-*.parquet")):
        rows += pq.read_table(path).to_pylist()
    rows.sort(key=lambda r: r["episode_index"])
    return rows


def public_view(row: dict) -> dict:
    """What `DatasetReader.episodes` shows: the row without stats columns, extras merged in."""
    out = {k: v for k, v in row.items() if not k.startswith("stats/") and k != "extras"}
    if row.get("extras"):
        out.update(json.loads(row["extras"]))
    return out


def row_stats(row: dict, features: dict) -> dict:
    stats = {}
    for name in features:
        if f"stats/{name}/mean" in row and row[f"stats/{name}/mean"] is not None:
            stats[name] = {key: np.asarray(row[f"stats/{name}/{key}"]) for key in STAT_KEYS}
    return stats


def chunk_rows(rows: list[dict], chunk: int) -> list[dict]:
    return [r for r in rows if r["episode_index"] // CHUNKS_SIZE == chunk]
