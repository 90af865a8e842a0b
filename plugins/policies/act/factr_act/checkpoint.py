"""Self-contained checkpoints: everything to rebuild the policy (config, feature spec, normalisation stats) and
everything to resume training exactly (optimizer, LR schedule, curriculum state, RNG state, step)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import torch

from factr_api.errors import FactrError

FORMAT = "factr-act/1"
# Fields that change only how a trained policy executes, not the network; they may differ on resume.
EXECUTION_ONLY = {"execution"}


def save_checkpoint(path: Path, payload: Mapping[str, Any]) -> Path:
    """Write atomically (temporary name, then rename) so a crash never leaves a truncated checkpoint."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": FORMAT, **payload}, tmp)
    os.replace(tmp, path)
    return path


def read_checkpoint(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FactrError(f"checkpoint not found: {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:
        raise FactrError(f"cannot read checkpoint {path}: {exc}") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise FactrError(f"{path} is not a factr ACT checkpoint (format {FORMAT!r} expected)")
    return blob


def load_model_state(model: torch.nn.Module, state: Mapping[str, torch.Tensor], where: str) -> None:
    """Load weights after checking every shape, so a mismatch is one clear message, not a torch traceback."""
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    wrong = [(k, tuple(state[k].shape), tuple(v.shape)) for k, v in own.items()
             if k in state and state[k].shape != v.shape]
    if missing or unexpected or wrong:
        parts = []
        if wrong:
            parts.append("shape mismatches " + ", ".join(f"{k}: checkpoint {a} vs config {b}" for k, a, b in wrong[:4]))
        if missing:
            parts.append(f"{len(missing)} weights missing from the checkpoint (e.g. {missing[:3]})")
        if unexpected:
            parts.append(f"{len(unexpected)} weights the config has no place for (e.g. {unexpected[:3]})")
        raise FactrError(f"{where}: the checkpoint does not match the policy config: " + "; ".join(parts)
                         + ". Use the config it was trained with")
    model.load_state_dict(state, strict=True)


def config_differences(saved: Mapping, current: Mapping, prefix: str = "") -> list[str]:
    """Dotted paths where two config dumps differ (execution settings excepted)."""
    out = []
    for key in sorted(set(saved) | set(current)):
        if not prefix and key in EXECUTION_ONLY:
            continue
        a, b = saved.get(key), current.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += config_differences(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key}: checkpoint {a!r}, config {b!r}")
    return out
