"""`DatasetWriter`: episode-atomic recording in the LeRobot v3.0 layout.

Commit order for one episode (what makes a crash or SIGKILL lose at most the episode being recorded):
1. its data file (`data/chunk-c/file-f.parquet`), written whole under a temporary name and renamed into place;
2. `meta/tasks.parquet` when the episode brings a new task;
3. its row in `meta/episodes/chunk-c/file-000.parquet` — **the commit point**: an episode exists when its row does;
4. `meta/stats.json` and `meta/info.json` (totals), derived from the rows, so a crash between 3 and 4 is repaired
   the next time the dataset is opened for writing. A data file without a row is an orphan and is removed on resume.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Optional

import numpy as np
import pyarrow as pa

from factr_api.data import layout
from factr_api.data.episodes import chunk_rows, make_row, read_rows, row_stats, rows_table
from factr_api.data.features import aggregate_stats, arrow_schema, episode_stats, normalize_features, stats_to_json
from factr_api.data.files import TMP_SUFFIX, atomic_write_json, atomic_write_table, read_tasks, tasks_table
from factr_api.data.png import encode_png
from factr_api.errors import FactrError


class DatasetWriter:
    """Write episodes to `root`; resume (append to) an existing dataset with the same features and fps.

    ``features``: name -> {"dtype": "float32"|"image"|..., "shape": [...], "names": [...], "info": {...}}
    (`info` holds units and sources, e.g. ``{"unit": "N·m", "source": "mujoco tau_ext"}``).
    ``min_free_mb``: refuse to start when the disk has less free space (a clear error before a session starts).
    """

    def __init__(
        self,
        root,
        features: dict,
        fps: float,
        *,
        robot_type: str = "",
        resume: bool = True,
        min_free_mb: float = 50.0,
        extra_info: Optional[dict] = None,
    ):
        self.root = Path(root)
        self.features = normalize_features(features)
        self.fps = float(fps)
        self.robot_type = robot_type
        self.extra_info = dict(extra_info or {})
        self._schema = arrow_schema(self.features)
        self._check_writable(min_free_mb)
        self._tasks: list[str] = read_tasks(self.root / layout.TASKS_PATH)
        self._rows: list[dict] = []
        if (self.root / layout.INFO_PATH).exists():
            if not resume:
                raise FactrError(f"{self.root} already holds a dataset; choose another root or allow resuming")
            self._resume()
        self._buffer: Optional[dict] = None
        self._write_meta()

    # ---- opening ----------------------------------------------------------------------------------------

    def _check_writable(self, min_free_mb: float) -> None:
        root = self.root
        try:
            root.mkdir(parents=True, exist_ok=True)
            probe = root / f".write-probe{TMP_SUFFIX}"
            probe.write_bytes(b"factr")
            probe.unlink()
        except OSError as exc:
            raise FactrError(
                f"cannot write the dataset at {root}: {exc.strerror or exc}. Choose a writable folder "
                "(record.root) or fix its permissions"
            ) from None
        free_mb = shutil.disk_usage(root).free / 1e6
        if free_mb < min_free_mb:
            raise FactrError(
                f"not enough free disk space for the dataset at {root}: {free_mb:.0f} MB free, at least "
                f"{min_free_mb:.0f} MB needed. Free some space or choose another record.root"
            )
        if not (root / layout.INFO_PATH).exists() and any(p for p in root.iterdir() if not p.name.startswith(".")):
            raise FactrError(f"{root} exists and is not a dataset (no {layout.INFO_PATH}); choose an empty folder")

    def _resume(self) -> None:
        try:
            info = json.loads((self.root / layout.INFO_PATH).read_text())
        except (OSError, ValueError) as exc:
            raise FactrError(f"cannot resume {self.root}: {layout.INFO_PATH} is unreadable ({exc})") from None
        problems = _schema_differences(info, self.features, self.fps)
        if problems:
            raise FactrError(
                f"cannot resume the dataset at {self.root}: its schema differs from this session's: "
                + "; ".join(problems)
                + ". Record into a new record.root, or use the same cameras/arms/fps as the dataset"
            )
        self._rows = read_rows(self.root / "meta" / "episodes")
        for i, row in enumerate(self._rows):
            if row["episode_index"] != i or not layout.data_file(self.root, i).exists():
                raise FactrError(f"dataset {self.root} is damaged: episode {i} is missing its data or metadata")
        self._remove_orphans()

    def _remove_orphans(self) -> None:
        """Data files no committed row points at (an episode killed between steps 1 and 3), and temp files."""
        committed = {layout.data_file(self.root, i) for i in range(len(self._rows))}
        for path in (self.root / "data").glob("chunk-*/*"):
            if path not in committed:
                path.unlink(missing_ok=True)
        for path in self.root.rglob(f"*{TMP_SUFFIX}"):
            path.unlink(missing_ok=True)

    # ---- recording --------------------------------------------------------------------------------------

    @property
    def num_episodes(self) -> int:
        return len(self._rows)

    @property
    def num_frames(self) -> int:
        return sum(r["length"] for r in self._rows)

    @property
    def recording(self) -> bool:
        return self._buffer is not None

    @property
    def frames_in_episode(self) -> int:
        return 0 if self._buffer is None else len(self._buffer["frame_index"])

    def begin_episode(self, task: str = "") -> int:
        """Start buffering a new episode; returns the index it will get when committed."""
        if self._buffer is not None:
            raise RuntimeError("an episode is already being recorded; end or discard it first")
        self._buffer = {name: [] for name in self._schema.names}
        self._task = task
        return self.num_episodes

    def add_frame(self, values: dict, timestamp: Optional[float] = None) -> None:
        """Append one frame: a value for every feature (images as RGB uint8 (H, W, 3), vectors as arrays)."""
        buf = self._buffer
        if buf is None:
            raise RuntimeError("begin_episode() first")
        missing = [n for n in self.features if n not in values]
        unknown = [n for n in values if n not in self.features]
        if missing or unknown:
            raise ValueError(f"frame features do not match the dataset: missing {missing}, unknown {unknown}")
        frame = len(buf["frame_index"])
        for name, spec in self.features.items():
            value = values[name]
            if spec["dtype"] == "image":
                img = np.asarray(value)
                if list(img.shape) != spec["shape"]:
                    raise ValueError(f"image '{name}' has shape {img.shape}, the dataset expects {spec['shape']}")
                buf[name].append(img)  # encoded at commit, so a discarded episode costs no PNG encoding
            else:
                arr = np.asarray(value, dtype=spec["dtype"]).reshape(-1)
                if arr.shape[0] != spec["shape"][0]:
                    raise ValueError(f"feature '{name}' has {arr.shape[0]} values, the dataset expects {spec['shape']}")
                buf[name].append(arr)
        buf["timestamp"].append(frame / self.fps if timestamp is None else float(timestamp))
        buf["frame_index"].append(frame)

    def discard_episode(self) -> None:
        """Drop the episode being recorded (re-record, failed sim episode). Nothing on disk changes."""
        self._buffer = None

    def end_episode(self, **extras) -> Optional[int]:
        """Commit the episode (see the module docstring); returns its index, or None for an empty episode.
        `extras` go to its metadata row (`success`, `object`, `seed`, `duration_s`, or anything JSON-able)."""
        buf, self._buffer = self._buffer, None
        if buf is None:
            raise RuntimeError("no episode is being recorded")
        length = len(buf["frame_index"])
        if length == 0:
            return None
        index, start = self.num_episodes, self.num_frames
        task = self._task
        if task not in self._tasks:
            self._tasks.append(task)
        arrays, stats = self._episode_columns(buf, index, start, self._tasks.index(task))
        try:
            atomic_write_table(layout.data_file(self.root, index), pa.Table.from_arrays(arrays, schema=self._schema))
            atomic_write_table(self.root / layout.TASKS_PATH, tasks_table(self._tasks))
            row = make_row(index, [task], length, start, stats, extras)
            chunk = index // layout.CHUNKS_SIZE
            atomic_write_table(layout.episodes_file(self.root, chunk),
                               rows_table(chunk_rows(self._rows, chunk) + [row], self.features))
        except OSError as exc:
            layout.data_file(self.root, index).unlink(missing_ok=True)
            raise FactrError(
                f"could not write episode {index} to {self.root}: {exc.strerror or exc}. The {index} episodes "
                "recorded before it are intact"
            ) from None
        self._rows.append(row)
        self._write_meta()
        return index

    def _episode_columns(self, buf: dict, index: int, start: int, task_index: int):
        length = len(buf["frame_index"])
        columns = {
            "timestamp": np.asarray(buf["timestamp"], dtype=np.float32),
            "frame_index": np.arange(length, dtype=np.int64),
            "episode_index": np.full(length, index, dtype=np.int64),
            "index": np.arange(start, start + length, dtype=np.int64),
            "task_index": np.full(length, task_index, dtype=np.int64),
        }
        stats = {}
        arrays = [pa.array(columns[n]) for n in layout.DEFAULT_FEATURES]
        for name, spec in self.features.items():
            values = np.stack(buf[name])
            stats[name] = episode_stats(values, spec)
            if spec["dtype"] == "image":
                blobs = [encode_png(img) for img in values]
                arrays.append(pa.StructArray.from_arrays([pa.array(blobs, pa.binary()), pa.nulls(length, pa.string())],
                                                         fields=list(self._schema.field(name).type)))
            elif spec["shape"] == [1]:
                arrays.append(pa.array(values.reshape(-1)))
            else:
                arrays.append(pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), spec["shape"][0]))
        for name in layout.DEFAULT_FEATURES:
            stats[name] = episode_stats(columns[name].reshape(-1, 1).astype(np.float64), {"dtype": "float64"})
        return arrays, stats

    # ---- metadata ---------------------------------------------------------------------------------------

    def info(self) -> dict:
        n = self.num_episodes
        return {
            "codebase_version": layout.CODEBASE_VERSION,
            "robot_type": self.robot_type,
            "total_episodes": n,
            "total_frames": self.num_frames,
            "total_tasks": len(self._tasks),
            "chunks_size": layout.CHUNKS_SIZE,
            "data_files_size_in_mb": 100,
            "video_files_size_in_mb": 500,
            "fps": self.fps,
            "splits": {"train": f"0:{n}"},
            "data_path": layout.DATA_PATH,
            "video_path": layout.VIDEO_PATH,
            "features": {**{k: dict(v) for k, v in layout.DEFAULT_FEATURES.items()}, **self.features},
            "factr": self.extra_info,
        }

    def _write_meta(self) -> None:
        all_features = {**layout.DEFAULT_FEATURES, **self.features}
        per_feature: dict[str, list] = {name: [] for name in all_features}
        for row in self._rows:
            for name, st in row_stats(row, all_features).items():
                per_feature[name].append(st)
        stats = {name: stats_to_json(aggregate_stats(sts), all_features[name])
                 for name, sts in per_feature.items() if sts}
        atomic_write_json(self.root / layout.STATS_PATH, stats)
        atomic_write_json(self.root / layout.INFO_PATH, self.info())

    def close(self) -> None:
        """Discard an unfinished episode; everything committed is already on disk."""
        self._buffer = None


def _schema_differences(info: dict, features: dict, fps: float) -> list[str]:
    problems = []
    if float(info.get("fps", -1)) != fps:
        problems.append(f"fps is {info.get('fps')} in the dataset, {fps} now")
    theirs = {k: v for k, v in info.get("features", {}).items() if k not in layout.DEFAULT_FEATURES}
    for name in sorted(set(theirs) | set(features)):
        if name not in features:
            problems.append(f"feature '{name}' is in the dataset but not recorded now")
        elif name not in theirs:
            problems.append(f"feature '{name}' is recorded now but not in the dataset")
        else:
            a, b = theirs[name], features[name]
            for key in ("dtype", "shape", "names"):
                if a.get(key) != b.get(key):
                    problems.append(f"feature '{name}' {key} is {a.get(key)} in the dataset, {b.get(key)} now")
    return problems
