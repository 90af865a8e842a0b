"""The stages of one experiment run, each reusing its finished result: recording (a dataset with enough
episodes), training (a DONE.json whose config fingerprint matches), evaluation (results.json with a DONE.json
stamp of the same config and checkpoint) and the scripted expert's evaluation. `Experiment` (factr_api.experiment)
composes the jobs; these run them.

Each stage stores the wall and CPU time its job took beside its result (`wall_s`, `cpu_s` in the DONE.json
stamp; the recording's in ``<out>/record_time.json``), and says how long it took in `self.stage_time`: its own
run's time, or, when it reused a finished result, the time stored with that result (marked `reused`; `None` times
for a result from a run made before stages stored their times)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

EXPERT_FOLDER = "scripted_expert"
RECORD_TIME_FILE = "record_time.json"  # in the experiment's folder: the dataset folder stays a plain dataset

RUN_ONLY_TRAIN_FIELDS = ("threads", "num_workers", "log_every", "tensorboard")


def _fingerprint(job, stage: str) -> str:
    """What a stage's result depends on (its job minus where outputs go), hashed: a rerun reuses a result
    only when nothing that shaped it changed."""
    import hashlib

    data = job.model_dump(mode="json")
    data.pop("job", None)
    data.pop("output_dir", None)
    if stage == "train":
        data.pop("eval", None)
    for section in ("train", "eval"):
        if isinstance(data.get(section), dict):
            data[section].pop("output", None)
    # how a stage runs, not what it computes: a new such setting must not invalidate finished work
    for key in RUN_ONLY_TRAIN_FIELDS:
        if isinstance(data.get("train"), dict):
            data["train"].pop(key, None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class StageTime:
    """How long a stage took: seconds of wall and of CPU time (the process that ran it, all its threads). For a
    reused stage (`reused`), the times stored when it ran; None where that run stored none."""

    wall_s: Optional[float]
    cpu_s: Optional[float]
    reused: bool = False

    def stamp(self) -> dict:
        """The keys stored with the stage's result."""
        return {"wall_s": self.wall_s, "cpu_s": self.cpu_s}

    @classmethod
    def from_stamp(cls, record: dict) -> "StageTime":
        """The stored times of a result being reused (None: stored before stages recorded them)."""
        wall, cpu = record.get("wall_s"), record.get("cpu_s")
        number = lambda v: v if isinstance(v, (int, float)) and not isinstance(v, bool) else None  # noqa: E731
        return cls(number(wall), number(cpu), reused=True)


@dataclass(frozen=True)
class StageResult:
    """What a stage task returns: the stage's value (a checkpoint or results path) and how long it took."""

    value: Any
    time: Optional[StageTime] = None


class _Clock:
    """Measures a block's wall and CPU time (`with _Clock() as clock: ...; clock.time`)."""

    def __enter__(self) -> "_Clock":
        self._t0, self._c0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.time = StageTime(round(time.perf_counter() - self._t0, 3), round(time.process_time() - self._c0, 3))


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _file_stamp(path) -> str:
    st = Path(path).stat()
    return f"{st.st_size}-{int(st.st_mtime)}"


class Stages:
    """What `Experiment` runs per stage (it provides `job`, `folder`, `registry`, `path`, `out`). Each stage sets
    `self.stage_time` (`StageTime`)."""

    stage_time: Optional[StageTime] = None

    def _record(self, job, console) -> None:
        from factr_api.data import DatasetReader
        from factr_api.data.files import atomic_write_json
        from factr_api.errors import FactrError
        from factr_api.runtime.jobs import run_job

        root = Path(job.record.root)
        # kept in the experiment's folder, naming the dataset and its size, so it never describes another one
        stamp_path = Path(self.out) / RECORD_TIME_FILE
        stamp = _read_json(stamp_path)
        have = 0
        if (root / "meta" / "info.json").is_file():
            try:
                have = DatasetReader(root).num_episodes
            except FactrError:
                have = 0
            ours = stamp.get("dataset") == str(root) and stamp.get("episodes") == have
            if have >= job.record.episodes:
                console.print(f"dataset {root}: {have} episodes already recorded; reusing it")
                self.stage_time = StageTime.from_stamp(stamp) if ours else StageTime(None, None, reused=True)
                return
            job = job.model_copy(update={"record": job.record.model_copy(
                update={"episodes": job.record.episodes - have})})
        with _Clock() as clock:
            run_job(job, self.registry, console)
        self.stage_time = clock.time
        try:
            total = DatasetReader(root).num_episodes
        except FactrError:
            return
        if have == 0:
            atomic_write_json(stamp_path, {"dataset": str(root), "episodes": total, **clock.time.stamp()})
        elif ours and None not in (stamp.get("wall_s"), stamp.get("cpu_s")):  # the earlier part's time + this
            atomic_write_json(stamp_path, {"dataset": str(root), "episodes": total,
                                           "wall_s": round(stamp["wall_s"] + clock.time.wall_s, 3),
                                           "cpu_s": round(stamp["cpu_s"] + clock.time.cpu_s, 3)})
        # else: episodes recorded by an unknown earlier run; the whole dataset's time is not known

    def _train(self, job, console) -> str:
        from factr_api.data.files import atomic_write_json
        from factr_api.provenance import source_version
        from factr_api.runtime.jobs import run_job

        done = Path(job.train.output) / "DONE.json"
        fingerprint = _fingerprint(job, "train")
        if done.is_file():
            record = json.loads(done.read_text())
            if record.get("fingerprint") == fingerprint and Path(record["checkpoint"]).is_file():
                console.print(f"{job.train.output}: trained already with this config; reusing {record['checkpoint']}")
                self.stage_time = StageTime.from_stamp(record)
                return record["checkpoint"]
        with _Clock() as clock:
            state = run_job(job, self.registry, console)
        self.stage_time = clock.time
        # the stamp that says "finished": written crash-safely, so a crash never leaves half a stamp
        atomic_write_json(done, {"checkpoint": state["checkpoint"], "fingerprint": fingerprint,
                                 **clock.time.stamp(), **source_version()})
        return state["checkpoint"]

    @staticmethod
    def _finished_checkpoint(job) -> str:
        """The checkpoint a finished training stamped in its DONE.json (what an eval task of a parallel run
        reads: the train task that wrote it finished before the eval task started)."""
        from factr_api.errors import FactrError

        done = Path(job.train.output) / "DONE.json"
        try:
            return json.loads(done.read_text())["checkpoint"]
        except (OSError, ValueError, KeyError):
            raise FactrError(f"{done}: no finished training to evaluate (run the method's training first)") from None

    @staticmethod
    def _trained_at(job) -> str | None:
        """The commit the method's checkpoint was trained at (its DONE.json stamp; None when not recorded)."""
        from factr_api.provenance import COMMIT_KEY

        done = Path(job.train.output) / "DONE.json"
        try:
            return json.loads(done.read_text()).get(COMMIT_KEY)
        except (OSError, ValueError):
            return None

    def _eval(self, method, slug, eval_pass, checkpoint, console, candidate=None):
        out = self.folder(slug, eval_pass)
        job = self.job("eval", method, eval_pass, candidate=candidate,
                       **{"eval.checkpoint": checkpoint, "eval.output": str(out), "eval.label": method.label,
                          "eval.report": False})
        return self.evaluate_job(job, out, checkpoint, console)

    def evaluate_job(self, job, out: Path, checkpoint, console):
        """Run an eval job into `out`, or reuse its results.json when it was made with this config and
        checkpoint (the DONE.json stamp beside it)."""
        from factr_api.data.files import atomic_write_json
        from factr_api.report import EvalResults
        from factr_api.runtime.jobs import run_job

        path = out / "results.json"
        fingerprint = _fingerprint(job, "eval") + "/" + _file_stamp(checkpoint)
        stamp = out / "DONE.json"
        record = _read_json(stamp) if path.is_file() else {}
        if record.get("fingerprint") == fingerprint:
            console.print(f"{path}: evaluated already with this config and checkpoint; reusing it")
            self.stage_time = StageTime.from_stamp(record)
            return EvalResults.load(path), path
        with _Clock() as clock:
            state = run_job(job, self.registry, console)
        self.stage_time = clock.time
        atomic_write_json(stamp, {"fingerprint": fingerprint, **clock.time.stamp()})
        return EvalResults.load(state["eval_results"]), Path(state["eval_results"])

    def _expert(self, eval_pass, console):
        from factr_api.data.files import atomic_write_json
        from factr_api.report import EvalResults
        from factr_api.runtime.build import build_rig
        from factr_api.runtime.evaluate import ScriptedExpertPolicy, evaluate

        out = self.folder(EXPERT_FOLDER, eval_pass)
        path, stamp = out / "results.json", out / "DONE.json"
        if path.is_file():
            self.stage_time = StageTime.from_stamp(_read_json(stamp))
            return EvalResults.load(path), path
        # any checkpoint path passes validation here; the expert needs none
        job = self.job("eval", None, eval_pass, **{"eval.checkpoint": str(self.path), "eval.output": str(out)})
        with _Clock() as clock:
            rig = build_rig(job, self.registry, with_leaders=False)
            try:
                result = evaluate(job, self.registry, ScriptedExpertPolicy(rig.task), label="Scripted expert",
                                  out_dir=out, console=console, rig=rig)
            finally:
                rig.close()
        self.stage_time = clock.time
        atomic_write_json(stamp, clock.time.stamp())  # its times only: the expert's results are reused as they are
        return result
