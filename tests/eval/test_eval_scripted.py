"""Evaluation counts what happened: deterministic scripted policies in the real MuJoCo pivot task, through the
same follower + safety path as any checkpoint, give the success counts they must."""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("factr_mujoco")

from factr_api.cli.common import registry  # noqa: E402
from factr_api.config import validate_job  # noqa: E402
from factr_api.runtime.build import build_rig  # noqa: E402
from factr_api.runtime.evaluate import ScriptedExpertPolicy, episode_seed, evaluate  # noqa: E402


class ExpertOn(ScriptedExpertPolicy):
    """The task's expert on the named objects; on any other object it holds the start pose (cannot succeed).
    With `replan`, it starts its script again when the object has been knocked down after a success."""

    def __init__(self, task, objects, replan=False):
        super().__init__(task)
        self.task, self.objects, self.replan = task, set(objects), replan

    def bind(self, world, task):
        super().bind(world, task)
        self.hold, self.t0, self.knocked = None, 0.0, False
        if self.replan and not hasattr(task, "_unwrapped_perturb"):
            # a scripted policy cannot see; it is told when the evaluator knocks the object down
            task._unwrapped_perturb = task.perturb

            def perturb(world, rng):
                task._unwrapped_perturb(world, rng)
                self.knocked = True

            task.perturb = perturb

    def act(self, observation):
        if self.task.variant.name not in self.objects:
            if self.hold is None:
                self.hold = np.array(observation["observation.state"])
            return self.hold
        if self.knocked:  # plan the pivot afresh
            self.knocked = False
            self._expert.reset(self._world)
            self.t0 = observation["t"]
        return super().act({**observation, "t": observation["t"] - self.t0})


def pivot_job(tmp_path, **eval_fields):
    data = {"job": "eval", "seed": 3, "output_dir": str(tmp_path), "task": {"type": "pivot"},
            "arms": [{"name": "arm", "follower": {"type": "mujoco", "arm": "panda"}}],
            "eval": {"checkpoint": "unused.pt", "object_sets": ["train"], "episodes": 1, "episode_time_s": 8.0,
                     "plot_episodes": [], **eval_fields}}
    return validate_job(data, registry())


@pytest.fixture(scope="module")
def reg():
    return registry()


def run(job, reg, make_policy, out):
    rig = build_rig(job, reg, with_leaders=False)
    try:
        return evaluate(job, reg, make_policy(rig.task), label="scripted", out_dir=out, rig=rig)
    finally:
        rig.close()


def test_per_object_counts_and_averages(tmp_path, reg):
    job = pivot_job(tmp_path)
    results, path = run(job, reg, lambda task: ExpertOn(task, {"wood_block"}), tmp_path / "a")
    counts = {o.name: (o.successes, o.trials) for o in results.objects}
    assert counts == {"wood_block": (1, 1), "blue_block": (0, 1)}
    assert str(results.set_count("train")) == "1/2"
    wood, blue = results.objects[0].episodes[0], results.objects[1].episodes[0]
    assert wood.seed == episode_seed(3, "wood_block", 0) and blue.seed == episode_seed(3, "blue_block", 0)
    assert 2.0 < wood.time_to_success_s < 8.0 and wood.duration_s == pytest.approx(wood.time_to_success_s)
    assert blue.time_to_success_s is None and blue.duration_s == pytest.approx(8.0, abs=0.01)
    assert Path(path).is_file()
    # the same seed gives the same episode, whatever ran before it
    again, _ = run(pivot_job(tmp_path, objects_per_set=1), reg, lambda task: ExpertOn(task, {"wood_block"}),
                   tmp_path / "b")
    assert again.objects[0].episodes[0].time_to_success_s == wood.time_to_success_s


def test_recovery_scores_the_second_attempt(tmp_path, reg):
    job = pivot_job(tmp_path, objects_per_set=1, recovery=True, recovery_time_s=8.0, plot_episodes=[0])
    replanning, _ = run(job, reg, lambda task: ExpertOn(task, {"wood_block"}, replan=True), tmp_path / "r")
    ep = replanning.objects[0].episodes[0]
    assert ep.success and ep.recovery_success is True
    assert str(replanning.recovery_count("train")) == "1/1"
    with np.load(tmp_path / "r" / ep.trace) as trace:
        assert float(trace["perturb_t"]) == pytest.approx(ep.time_to_success_s, abs=0.01)
        # the knock-down really happened: the second success took a new pivot, seconds after the first
        assert ep.duration_s > float(trace["perturb_t"]) + 2.0
    # the plain expert has finished its script and stays put after the knock-down: the second attempt fails
    plain, _ = run(job, reg, lambda task: ExpertOn(task, {"wood_block"}), tmp_path / "p")
    ep = plain.objects[0].episodes[0]
    assert ep.success and ep.recovery_success is False
    assert ep.duration_s == pytest.approx(ep.time_to_success_s + 8.0, abs=0.01)
    assert str(plain.recovery_count("train")) == "0/1"
