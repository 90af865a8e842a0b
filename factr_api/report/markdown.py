"""The report: a markdown file (tables in the paper's style, plots next to it) from one or more results files."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Sequence

from factr_api.report.attention import CONTACT_NM, summarise_seeds
from factr_api.report.attention_figure import FIGURE_NAME, write_attention_compare
from factr_api.report.plots import load_trace, plot_episode, plot_success
from factr_api.report.results import EvalResults
from factr_api.report.tables import attention_table, ordered_sets, recovery_table, success_table


def write_report(results: Sequence[EvalResults], out_dir: str | Path, title: str = "",
                 results_paths: Optional[Sequence[str | Path]] = None, plots: bool = True,
                 preamble: str = "", name: str = "report.md", tables: bool = True,
                 seed_results: Optional[Sequence[tuple]] = None) -> Path:
    """Write ``<out_dir>/<name>`` and its plots; return the markdown path.

    `results_paths` (same order as `results`) lets episode traces, stored relative to their results file, be found
    and plotted (one attention/torque figure per traced episode), and the attention section written: its table
    and `attention_compare.png`, the paper's attention figure (one panel per method with force attention, the same
    episode; `factr_api.report.attention_figure`). `tables=False` leaves the success/recovery tables out (a caller
    that writes its own tables in `preamble`).

    `seed_results`, for `results` pooled over several seeds (a multi-seed `factr experiment`, whose pooled rows
    keep only the first seed's traces): [(seed, that seed's rows in `results`' order, their results paths)]. The
    attention table then pools every seed's traced episodes, each trace found beside its own seed's results
    file, and the attention figure shows the first seed's episode (a seeded episode is the same for every method
    only within one seed). With one seed or none, the attention section reads `results` and `results_paths`.
    """
    if not results:
        raise ValueError("write_report needs at least one result")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tasks = sorted({r.task for r in results})
    sets = ordered_sets(results)
    lines = [f"# {title or 'Evaluation: ' + ', '.join(tasks)}", ""]
    if preamble:
        lines += [preamble.rstrip(), ""]
    episodes = sorted({r.episodes_per_object for r in results})
    lines += [
        f"Task: {', '.join(tasks)}. Episodes per object: {', '.join(map(str, episodes))}. "
        f"Seeds: {', '.join(sorted({str(r.seed) for r in results}))}.",
        "",
    ]
    if tables:
        lines += _tables(results, sets)
    lines += _attention(results, results_paths or [], sets, out_dir, plots, seed_results or [])
    lines += _plots(results, sets, out_dir, results_paths) if plots else []
    lines += _runs(results)
    path = out_dir / name
    path.write_text("\n".join(lines) + "\n")
    return path


def _tables(results, sets) -> list[str]:
    lines = [
        "## Success per object",
        "",
        success_table(results, sets),
        "",
        "Set averages pool the set's episodes (equal to the mean of per-object rates when every object has the "
        "same number of trials).",
        "",
    ]
    if any(r.recovery for r in results):
        lines += [
            "## Recovery",
            "",
            "After the first success the object is knocked down and the second attempt is scored; counted over the "
            "episodes whose first attempt succeeded.",
            "",
            recovery_table(results, sets),
            "",
        ]
    return lines


def _attention(results, results_paths, sets, out_dir: Path, plots: bool, seed_results) -> list[str]:
    pooled = len(seed_results) > 1
    sources = [(seed_rows, seed_paths) for _, seed_rows, seed_paths in seed_results] if pooled else \
        [(results, results_paths)]
    rows = summarise_seeds(sources)
    over = ("the traced episodes of every seed (seeds "
            f"{', '.join(str(seed) for seed, _, _ in seed_results)}, pooled: each episode counts once)"
            if pooled else "the traced episodes")
    if not rows:
        if plots:  # no figure either: drop one an earlier report left here
            (out_dir / FIGURE_NAME).unlink(missing_ok=True)
        return []
    lines = ["## Attention to force", "",
             f"Mean cross-attention of the action tokens on the force token (first decoder layer), over {over}, "
             f"before/without contact and in contact (torque norm > {CONTACT_NM:g} N·m above its start level).", "",
             attention_table(rows, sets), ""]
    if not plots:
        return lines
    if pooled:  # one seed's episode: the same seeded episode for every method holds only within one seed
        seed, first_rows, first_paths = seed_results[0]
        return lines + _attention_figure(first_rows, first_paths, out_dir, seed)
    return lines + _attention_figure(results, results_paths, out_dir)


def _attention_figure(results, results_paths, out_dir: Path, seed=None) -> list[str]:
    """The paper's mode-switching figure: one panel per method with force attention, the same episode (of
    `seed`, the first seed, in a report pooling several)."""
    drawn, with_force, left_out = write_attention_compare(results, results_paths, out_dir, seed=seed)
    skipped = f" Left out (no force attention in their traces): {', '.join(left_out)}." if left_out else ""
    if seed is not None:
        skipped += (f" One seed's episode (seed {seed}, the first): an episode is the same for every method only "
                    "within one seed; the table above pools the seeds.")
    if drawn is None:
        of_seed = "" if seed is None else f" of seed {seed}"
        return [f"No traced episode{of_seed} is common to every method with force attention "
                f"({', '.join(with_force)}), "
                "so there is no side-by-side attention figure; trace the same episodes (`eval.plot_episodes`) "
                f"for every method.{skipped}", ""]
    comparison, png = drawn
    derived = (" Dashed orange: 1 − α_F, where a trace held no vision attention."
               if any(p.vision_derived for p in comparison.panels) else "")
    return [f"Attention over time in the same episode, {comparison.description}, for every method with force "
            f"attention (the paper's figure on mode switching): force token (blue, α_F) and vision tokens (orange, "
            f"α_V) of the first decoder layer, contact shaded grey.{derived}{skipped}", "",
            f"![attention to force and vision, {comparison.description}]({os.path.relpath(png, out_dir)})", ""]


def _plots(results, sets, out_dir: Path, results_paths) -> list[str]:
    tasks = sorted({r.task for r in results})
    bars = plot_success(results, sets, out_dir / "success.png", title=", ".join(tasks))
    lines = ["## Plots", "", f"![success per set]({bars.name})", ""]
    for i, r in enumerate(results):
        base = Path(results_paths[i]).parent if results_paths else None
        for obj in r.objects:
            for ep in obj.episodes:
                if not ep.trace or base is None:
                    continue
                trace_path = base / ep.trace
                if not trace_path.is_file():
                    continue
                png = out_dir / "plots" / f"{_slug(r.label)}_{obj.name}_ep{ep.index}.png"
                outcome = "success" if ep.success else "failure"
                plot_episode(load_trace(trace_path), png,
                             title=f"{r.label} — {obj.name} ({obj.set}), episode {ep.index}: {outcome}")
                rel = os.path.relpath(png, out_dir)
                lines += [f"{r.label}, {obj.name} ({obj.set}), episode {ep.index} ({outcome}):", "",
                          f"![{r.label} {obj.name} episode {ep.index}]({rel})", ""]
                lines += _video_lines(r, obj, ep, base, out_dir)
    return lines


def _video_lines(r, obj, ep, base: Path, out_dir: Path) -> list[str]:
    """A link to the episode's video, when the evaluation wrote one (MP4, or an animated PNG shown inline)."""
    video = ep.video
    if not video or not (base / video).is_file():
        return []
    rel = os.path.relpath(base / video, out_dir)
    caption = (f"Video of {r.label}, {obj.name}, episode {ep.index}: left, the camera the policy saw; right, the "
               "torque norm (orange, top) and the attention to the force token (blue, bottom, 0 to 1, when the "
               "policy reports it), bright up to the white line that marks the frame's time.")
    if rel.endswith(".png"):
        return [caption, "", f"![{r.label} {obj.name} episode {ep.index} video]({rel})", ""]
    return [caption, "", f"[▶ {Path(rel).name}]({rel})", ""]


def _runs(results) -> list[str]:
    lines = ["## Runs", "", "| Method | Checkpoint | Policy | Wall time (s) |", "|:---|:---|:---|:---:|"]
    for r in results:
        policy = ", ".join(f"{k}={v}" for k, v in r.policy.items()) or "—"
        wall = f"{r.wall_time_s:.0f}" if r.wall_time_s is not None else "—"
        lines.append(f"| {r.label} | `{r.checkpoint}` | {policy} | {wall} |")
    versions = {}
    for r in results:
        versions.update(r.versions)
    if versions:
        lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in sorted(versions.items())) + "."]
    return lines


def _slug(text: str) -> str:
    return "".join(c.lower() if c.isalnum() else "_" for c in text).strip("_") or "method"
