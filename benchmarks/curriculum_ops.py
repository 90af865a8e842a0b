"""Cost of the curriculum operators per training batch; prints one JSON object.

Sizes: the CPU preset (32 x 3 x 128 x 128 images, 32 x 65 x 192 tokens) and the paper preset
(128 x 3 x 224 x 224 images, 128 x 197 x 768 ViT-B tokens). Pixel operators are timed forward only (they act on
the input, which needs no gradient); latent operators forward and forward + backward (they sit in the graph).

    .venv/bin/python benchmarks/curriculum_ops.py                 # CPU, both presets
    .venv/bin/python benchmarks/curriculum_ops.py --preset cpu --repeats 7 --threads 1
    .venv/bin/python benchmarks/curriculum_ops.py --device cuda   # on a GPU machine
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import torch

from factr_curriculum.config import BlurOperatorConfig, DownsampleOperatorConfig
from factr_curriculum.operators import BlurOperator, DownsampleOperator

PRESETS = {
    "cpu": {"pixel": (32, 3, 128, 128), "latent": (32, 65, 192)},
    "paper": {"pixel": (128, 3, 224, 224), "latent": (128, 197, 768)},
}
SIGMAS = (1.0, 5.0, 20.0)


def operators():
    yield "blur/pixel", BlurOperator(BlurOperatorConfig(space="pixel"))
    yield "downsample/pixel", DownsampleOperator(DownsampleOperatorConfig(space="pixel"))
    for axis in ("tokens", "features"):
        yield f"blur/latent/{axis}", BlurOperator(BlurOperatorConfig(space="latent", axis=axis))
        yield f"downsample/latent/{axis}", DownsampleOperator(DownsampleOperatorConfig(space="latent", axis=axis))


def _sync(device):
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def time_ms(fn, device, repeats: int) -> dict:
    """min and median wall time of `fn` in ms. On a shared machine the min is the better estimate of the
    operator's own cost; the median shows the contention."""
    fn()  # warm-up: kernel matrices cached, allocator primed
    _sync(device)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        _sync(device)
        samples.append((time.perf_counter() - t0) * 1e3)
    return {"min": round(min(samples), 3), "median": round(statistics.median(samples), 3)}


def run(preset: str, device: torch.device, repeats: int) -> dict:
    out = {}
    gen = torch.Generator(device=device).manual_seed(0)
    for name, op in operators():
        shape = PRESETS[preset][op.space]
        x = torch.rand(shape, generator=gen, device=device)
        row = {"shape": list(shape)}
        for sigma in SIGMAS:
            row[f"sigma={sigma:g}_forward_ms"] = time_ms(lambda: op(x, sigma, training=True), device, repeats)
            if op.space == "latent":
                xg = x.clone().requires_grad_(True)
                # a dense upstream gradient, as in training (.sum() would give a stride-0 one and slow paths)
                upstream = torch.rand(shape, generator=gen, device=device)

                def fwd_bwd():
                    op(xg, sigma, training=True).backward(upstream)
                    xg.grad = None

                row[f"sigma={sigma:g}_fwd_bwd_ms"] = time_ms(fwd_bwd, device, repeats)
        out[name] = row
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", choices=["cpu", "paper", "all"], default="all")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--threads", type=int, default=None, help="torch intra-op threads (default: torch's choice)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    presets = ["cpu", "paper"] if args.preset == "all" else [args.preset]
    result = {
        "benchmark": "curriculum_ops",
        "device": torch.cuda.get_device_name(device) if device.type == "cuda" else platform.processor() or "cpu",
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "repeats": args.repeats,
        "statistic": "ms per batch, min and median over repeats",
        "results": {p: run(p, device, args.repeats) for p in presets},
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
