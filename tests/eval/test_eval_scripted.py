"""Evaluation counts what happened: deterministic scripted policies in the real MuJoCo pivot task, through the
same follower + safety path as any checkpoint, give exactly the success counts they must.

`StandItUp` is a privileged scripted policy: on the objects it is given it stands the block on its end (the
pivot task's goal state) and keeps the arm still, so the task's own success detector (upright, resting, still,
untouched, for its hold time) must fire; on every other object it only holds the arm, which cannot succeed.
Unlike the task's expert its outcome does not depend on manipulation tuning, so the counts are exact.
"""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("factr_mujoco")

from factr_api.cli.common import registry  # noqa: E402
from factr_api.config import validate_job  # noqa: E402
from factr_api.runtime.build import build_rig  # noqa: E402
from factr_api.runtime.evaluate import ScriptedExpertPolicy, episode_seed, evaluate  # noqa: E402

UPRIGHT_BOX = np.array([np.sqrt(0.5), 0.0, -np.sqrt(0.5), 0.0])  # wxyz: the box's long local x axis -> world z


class StandItUp(ScriptedExpertPolicy):
    def __init__(self, task, objects, again_after_knockdown=True):
        super().__init__(task)
        self.task, self.objects, self.again = task, set(objects), again_after_knockdown

    def bind(self, world, task):
        super().bind(world, task)
        self.hold, self.todo = None, True
        if not hasattr(task, "_plain_perturb"):
            # a scripted policy cannot see: the evaluator's knock-down is reported to it
            task._plain_perturb = task.perturb

            def perturb(world, rng):
                task._plain_perturb(world, rng)
                self.todo = self.again

            task.perturb = perturb

    def act(self, observation):
        if self.hold is None:
            self.hold = np.array(observation["observation.state"])
        if self.todo and self.task.variant.name in self.objects:
            self.todo = False
            pos, _ = self._world.object_pose()
            half_length = self.task.variant.size[0]
            self._world.set_object_pose([pos[0], pos[1], half_length + 0.002], UPRIGHT_BOX)
        return self.hold


def pivot_job(tmp_path, **eval_fields):
    data = {"job": "eval", "seed": 3, "output_dir": str(tmp_path), "task": {"type": "pivot"},
            "arms": [{"name": "arm", "follower": {"type": "mujoco", "arm": "panda"}}],
            "eval": {"checkpoint": "unused.pt", "object_sets": ["train", "test"], "objects_per_set": 2,
                     "episodes": 2, "episode_time_s": 2.0, "plot_episodes": [], **eval_fields}}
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


def test_per_object_counts_and_set_averages(tmp_path, reg):
    stand = {"wood_block", "long_red_block"}  # one train and one test object
    results, path = run(pivot_job(tmp_path), reg, lambda task: StandItUp(task, stand), tmp_path / "a")
    counts = {o.name: (o.set, o.successes, o.trials) for o in results.objects}
    assert counts == {"wood_block": ("train", 2, 2), "blue_block": ("train", 0, 2),
                      "long_red_block": ("test", 2, 2), "checker_block": ("test", 0, 2)}
    assert (str(results.set_count("train")), str(results.set_count("test"))) == ("2/4", "2/4")
    wood = results.objects[0].episodes
    assert [e.seed for e in wood] == [episode_seed(3, "wood_block", i) for i in (0, 1)]
    # success needs the task's hold time: it cannot be detected at once, and it ends the episode
    for e in wood:
        assert 0.3 < e.time_to_success_s < 2.0 and e.duration_s == pytest.approx(e.time_to_success_s)
    for e in results.objects[1].episodes:
        assert e.time_to_success_s is None and e.duration_s == pytest.approx(2.0, abs=0.01)
    assert Path(path).is_file()


def test_recovery_scores_the_second_attempt(tmp_path, reg):
    job = pivot_job(tmp_path, object_sets=["train"], objects_per_set=1, episodes=1, recovery=True,
                    recovery_time_s=2.0, plot_episodes=[0])
    again, _ = run(job, reg, lambda task: StandItUp(task, {"wood_block"}), tmp_path / "r")
    ep = again.objects[0].episodes[0]
    assert ep.success and ep.recovery_success is True
    assert str(again.recovery_count("train")) == "1/1"
    with np.load(tmp_path / "r" / ep.trace) as trace:
        knocked = float(trace["perturb_t"])
    assert knocked == pytest.approx(ep.time_to_success_s, abs=0.01)
    # the second success needs the hold time again after the knock-down
    assert ep.duration_s > knocked + 0.3
    once, _ = run(job, reg, lambda task: StandItUp(task, {"wood_block"}, again_after_knockdown=False),
                  tmp_path / "o")
    ep = once.objects[0].episodes[0]
    assert ep.success and ep.recovery_success is False
    assert ep.duration_s == pytest.approx(ep.time_to_success_s + 2.0, abs=0.01)
    assert str(once.recovery_count("train")) == "0/1"


def test_the_tasks_expert_as_a_policy_is_deterministic(tmp_path, reg):
    """The scripted expert through the eval path: the same seed gives the same episode."""
    job = pivot_job(tmp_path, object_sets=["train"], objects_per_set=1, episodes=1, episode_time_s=3.0)
    a, _ = run(job, reg, lambda task: ScriptedExpertPolicy(task), tmp_path / "e1")
    b, _ = run(job, reg, lambda task: ScriptedExpertPolicy(task), tmp_path / "e2")
    ea, eb = a.objects[0].episodes[0], b.objects[0].episodes[0]
    assert (ea.success, ea.duration_s, ea.time_to_success_s) == (eb.success, eb.duration_s, eb.time_to_success_s)


def box_lift_job(tmp_path, reg, **eval_fields):
    data = {"job": "eval", "seed": 0, "output_dir": str(tmp_path), "task": {"type": "box_lift"},
            "arms": [{"name": "left", "follower": {"type": "mujoco", "arm": "panda"}},
                     {"name": "right", "follower": {"type": "mujoco", "arm": "panda"}}],
            "eval": {"checkpoint": "unused.pt", "object_sets": ["train"], "episodes": 1, "plot_episodes": [],
                     **eval_fields}}
    return validate_job(data, reg)


def test_box_lift_expert_lifts_through_the_eval_safety_path(tmp_path, reg):
    """Two arms, the supervisors and the bimanual collision filter between the expert and the followers: its
    first targets are where the arms stand (no start-up alignment) and its phases wait for the real hands, so
    the reference row of a box-lift report is not a row of failures."""
    results, _ = run(box_lift_job(tmp_path, reg), reg, lambda task: ScriptedExpertPolicy(task), tmp_path / "b")
    assert [(o.name, o.successes) for o in results.objects] == [("cardboard_box", 1), ("blue_box", 1)]
    for o in results.objects:
        ep = o.episodes[0]
        assert "startup_gate" not in ep.safety_events, ep.safety_events
        assert ep.time_to_success_s < 10.0


def test_box_lift_expert_grasps_again_after_the_knock_down(tmp_path, reg):
    """The paper's recovery protocol on the reference row: the box is put back on the table at a new spot after
    the first lift; the expert notices its hands are empty and lifts it again."""
    job = box_lift_job(tmp_path, reg, objects_per_set=1, recovery=True)
    results, _ = run(job, reg, lambda task: ScriptedExpertPolicy(task), tmp_path / "r")
    ep = results.objects[0].episodes[0]
    assert ep.success and ep.recovery_success is True, ep
    assert ep.duration_s > ep.time_to_success_s + 2.0  # a second grasp and a second 2 s hold
