"""`factr calibrate` — find a Dynamixel leader's joint offsets (and signs) against a known pose and store them
(needs the factr-dynamixel plugin)."""

from __future__ import annotations

from typing import List, Optional

import typer

from factr_api.errors import ConfigError, FactrError

NEEDS_PLUGIN = "`factr calibrate` needs the Dynamixel plugin, which is not installed: pip install factr-dynamixel"


def _leader_config(path: str, arm: int, overrides: list[str]):
    """The dynamixel leader config in `path`: a bare leader config (`type: dynamixel` at the top) or a job."""
    from factr_api.config.compose import apply_overrides, load_yaml

    data = load_yaml(path)
    if data.get("type") is not None:
        from pydantic import ValidationError

        from factr_dynamixel.config import DynamixelLeaderConfig

        if data["type"] != "dynamixel":
            raise ConfigError("type", f"`factr calibrate` calibrates a 'dynamixel' leader, not '{data['type']}'")
        data = apply_overrides(data, overrides)
        try:
            return DynamixelLeaderConfig.model_validate(data)
        except ValidationError as exc:
            err = exc.errors(include_url=False)[0]
            where = ".".join(str(p) for p in err["loc"])
            msg = err["msg"].removeprefix("Value error, ")
            raise ConfigError(where, msg) from None
    from factr_api.cli.common import load

    job, _ = load(path, overrides)
    if not 0 <= arm < len(job.arms):
        raise ConfigError("arms", f"--arm {arm} does not exist; the job has {len(job.arms)} arm(s)")
    leader = job.arms[arm].leader
    if leader is None or leader.type != "dynamixel":
        raise ConfigError(f"arms.{arm}.leader", "`factr calibrate` needs a leader of type 'dynamixel' here, found "
                                                f"{'none' if leader is None else repr(leader.type)}")
    return leader


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate(
        config: str = typer.Argument(..., help="job YAML, or a leader YAML with `type: dynamixel`"),
        arm: int = typer.Option(0, "--arm", help="which arm of the job"),
        exact: bool = typer.Option(False, "--exact", help="keep measured offsets instead of snapping to 90° steps"),
        find_signs: bool = typer.Option(False, "--find-signs", help="also measure joint directions"),
        yes: bool = typer.Option(False, "--yes", "-y", help="do not wait for Enter (arm already in pose)"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="override a field: --set a.b=value"),
    ):
        """Calibrate a Dynamixel leader against its calibration pose; the result is stored per leader_id and
        reused at every launch."""
        try:
            from factr_dynamixel.calibrate import calibrate_leader
        except ImportError:
            raise FactrError(NEEDS_PLUGIN) from None
        leader_cfg = _leader_config(config, arm, set_ or [])
        if find_signs and yes:
            raise FactrError("--find-signs needs the operator to move the arm between two readings; drop --yes")
        wait = None if yes else (lambda msg: typer.prompt(f"{msg}, then press Enter", default="",
                                                          show_default=False))
        cal, path = calibrate_leader(leader_cfg, mode="exact" if exact else "quarter_turn", find_signs=find_signs,
                                     wait=wait)
        typer.echo(f"calibration of '{cal.leader_id}' saved to {path}")
        for i, (o, s) in enumerate(zip(cal.offsets, cal.signs)):
            typer.echo(f"  joint {i + 1}: offset {o:+.4f} rad, sign {s:+d}")
