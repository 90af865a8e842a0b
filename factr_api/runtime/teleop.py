"""The `teleop` stage: bilateral teleoperation, one arm or two, until the duration, a stop key, Ctrl-C or the
soft e-stop. In simulation the task's scripted expert is the operator (object from `record.object_set`, or the
task's first training object) and the session runs in lockstep, faster than real time."""

from __future__ import annotations

from pathlib import Path

from factr_api.runtime.controls import KeyboardControls
from factr_api.runtime.live import live
from factr_api.runtime.setup import end_of_stage, make_session, object_variants, report, reset_sim_episode, save_session


def run(job, registry, console, state) -> None:
    session = make_session(job, registry)
    rig = session.rig
    saved = None
    try:
        session.connect()
        duration = job.teleop.duration_s
        if rig.task is not None:
            variants = object_variants(rig.task, job.record.object_set if job.record else "train")
            reset_sim_episode(session, variants[0], job.seed)
            if duration is None and session.clock.simulated:
                duration = rig.task.max_duration_s  # lockstep has no person to stop it
        else:
            session.start()
        controls = KeyboardControls.for_console(console, session.estop)
        with controls, live(console, session, job.teleop.live):
            reason = session.run(duration, until=lambda: controls.stop)
        session.shutdown()
        saved = save_session(Path(job.output_dir) / "teleop_session.json", session, ended=reason)
        state["teleop_session"] = str(saved)
    finally:
        session.shutdown()
        problems = rig.close()
        session.estop.uninstall()
        for p in problems:
            console.print(f"[red]close:[/] {p}")
    report(console, session, saved)
    end_of_stage(session, job, "teleop", f"the session record is saved at {saved}")
