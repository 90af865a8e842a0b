"""`factr experiment --set`: what the command line changes in an experiment file.

- ``base.KEY=VALUE`` changes the shared job config (after the preset's base overrides), as it always has;
- ``methods[LABEL].KEY=VALUE`` changes one method's jobs (its training and evaluations, and every one of its
  candidates), on top of everything the file gives that method, so a smoke run can shorten a method's own
  settings without a copy of the file.

The layers of a method's job, each over the ones before it: the file's ``base`` < the preset's base overrides
< ``--set base.*`` < the method's ``set`` < the method's ``presets[<preset>]`` < a candidate's ``set`` <
``--set methods[LABEL].*``; an evaluation pass's ``set`` (and a selection's ``select.set``) still apply on top,
for their evaluations only. Anything else is a config error (exit 2): a key that is neither ``base.`` nor
``methods[LABEL].``, or a label the file does not have.
"""

from __future__ import annotations

from typing import Iterable, Sequence

from factr_api.errors import ConfigError

METHOD_PREFIX = "methods["
FORMS = "base.KEY=VALUE or methods[LABEL].KEY=VALUE (e.g. base.train.steps=50, methods[FACTR].train.steps=50)"


def split_overrides(items: Iterable[str], labels: Sequence[str]) -> tuple[list[str], dict[str, list[str]]]:
    """The command line's ``--set`` strings as (``base``-level overrides, passed on as they are; per method label,
    ``KEY=VALUE`` overrides of that method). Raises one ConfigError naming what is wrong and what is valid."""
    base: list[str] = []
    per_method: dict[str, list[str]] = {}
    for item in items:
        text = item.strip()
        if not text.startswith(METHOD_PREFIX):
            key = text.split("=", 1)[0].strip()
            if "=" in text and key != "base" and not key.startswith("base."):
                raise ConfigError("--set", f"'{item}': an experiment's overrides are {FORMS}")
            base.append(item)  # base.* exactly as before (apply_overrides words its own mistakes)
            continue
        label = _label(text, labels)
        rest = text[len(METHOD_PREFIX) + len(label) + 1:]  # after "methods[LABEL]"
        if not rest.startswith(".") or "=" not in rest or not rest[1:].split("=", 1)[0].strip(" ."):
            raise ConfigError("--set", f"'{item}': after methods[{label}] comes .KEY=VALUE, e.g. "
                                       f"methods[{label}].train.steps=50")
        if rest[1:].startswith("candidates"):
            raise ConfigError("--set", f"'{item}': methods[{label}].KEY=VALUE applies to every candidate of "
                                       f"{label}; one candidate alone is changed in the file, not from the "
                                       "command line")
        per_method.setdefault(label, []).append(rest[1:])
    return base, per_method


def _label(text: str, labels: Sequence[str]) -> str:
    """The file's label that ``methods[...]`` names (labels may hold dots, spaces or '='; the longest whose
    closing bracket is followed by the key wins, so a label that is a prefix of another is still reachable)."""
    body = text[len(METHOD_PREFIX):]
    matches = [label for label in labels if body.startswith(label + "]")]
    if matches:
        return max(matches, key=len)
    written = body.split("]", 1)[0] if "]" in body else body.split("=", 1)[0]
    raise ConfigError("--set", f"'{text}': no method labelled '{written}' in this file; its methods are "
                               f"{list(labels)} (write the label exactly, e.g. methods[{labels[0]}].train.steps=50)")


def check_presets_apply(label: str, preset: str | None, preset_set: dict | None, candidate: str,
                        candidate_set: dict | None) -> None:
    """A method preset key that a candidate's ``set`` replaces wholesale (the candidate sets a block above it,
    e.g. ``train.curriculum: {...}`` over the preset's ``train.curriculum.scheduler.warmup_steps``) never applies:
    the layers above put the candidate last. Say so before anything runs rather than train with the file's
    intention silently lost (a pivot run did, in session 6)."""
    for key in preset_set or {}:
        for block in candidate_set or {}:
            if key.startswith(f"{block}."):
                raise ConfigError(
                    f"methods[{label}].presets.{preset}.{key}",
                    f"never applies: candidate '{candidate}' sets the whole '{block}' block, which replaces it "
                    f"(a candidate's set is applied after the method's presets); give the candidate dotted keys "
                    f"below '{block}' (e.g. {block}.<field>: value) so the preset's value survives, or put the "
                    "value into each candidate")
