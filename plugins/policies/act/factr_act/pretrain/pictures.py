"""Pictures of a `factr pretrain` run for the docs: the loss curve (`loss.json`) and MAE reconstructions of soup
images (masked input | reconstruction with the visible patches pasted back | original).

    .venv/bin/python -m factr_act.pretrain.pictures RUN_DIR SOUP_ROOT OUT_DIR [--images 6]

Use a soup the run did not train on (another seed) for the reconstructions; the last line printed is the MAE loss on
that whole soup, of the trained weights and of the same network untrained (JSON).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def loss_figure(loss_json: Path, out: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    data = json.loads(Path(loss_json).read_text())
    steps, loss = np.asarray(data["step"]), np.asarray(data["loss"])
    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=110)
    ax.plot(steps, loss, lw=0.6, alpha=0.4, label="per step")
    k = max(1, len(loss) // 30)
    if len(loss) > k:
        smooth = np.convolve(loss, np.ones(k) / k, mode="valid")
        ax.plot(steps[k - 1:], smooth, lw=1.6, label=f"mean of {k}")
    ax.set_xlabel("step")
    ax.set_ylabel("MAE loss (masked patches, norm. pixels)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def load_mae(weights: Path, trained: bool = True):
    """The MaeViT of a `mae.pt` in eval mode: its trained weights, or (trained=False) the same architecture at
    its seeded initialisation, the baseline a held-out loss is read against."""
    import torch

    from factr_act.checkpoint import safe_torch_load
    from factr_act.pretrain.config import MaeModelConfig
    from factr_act.pretrain.mae import MaeViT

    blob = safe_torch_load(weights, "pretrain weights")
    with torch.random.fork_rng():  # the run's seeded initialisation, without touching the caller's generator
        torch.manual_seed(int(blob["config"].get("seed", 0)))
        model = MaeViT(MaeModelConfig(**blob["config"]["model"]), blob["config"]["image_size"])
    if trained:
        model.load_mae_state_dict(blob["model"])
    return model.eval()


def _images01(images_u8):
    """(N, H, W, 3) uint8 -> (N, 3, H, W) float 0..1, what MaeViT takes."""
    import torch

    return torch.from_numpy(images_u8).permute(0, 3, 1, 2).float() / 255.0


def heldout_loss(weights: Path, images_u8, trained: bool = True, seed: int = 0, batch: int = 64) -> float:
    """The MAE loss (masked patches, per-patch normalised pixels: the training objective, no augmentation) on
    `images_u8` (N, H, W, 3), averaged over batches with seeded masks. Use a soup the run never trained on; a
    model that predicts the patch mean scores about 1.0 against normalised pixels."""
    import torch

    model = load_mae(weights, trained)
    x = _images01(images_u8)
    generator = torch.Generator().manual_seed(seed)
    total, count = 0.0, 0
    with torch.no_grad():
        for i in range(0, len(x), batch):
            chunk = x[i:i + batch]
            total += float(model(chunk, generator)) * len(chunk)
            count += len(chunk)
    return total / count


def reconstruction_figure(weights: Path, images_u8, out: Path, seed: int = 0) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    model = load_mae(weights)
    x = _images01(images_u8)
    masked, recon = model.reconstruct(x, torch.Generator().manual_seed(seed))
    n = len(x)
    fig, axes = plt.subplots(3, n, figsize=(1.6 * n, 5.0), dpi=110)
    for j in range(n):
        for i, (img, name) in enumerate(((masked, "masked 75 %"), (recon, "reconstruction"), (x, "original"))):
            ax = axes[i, j] if n > 1 else axes[i]
            ax.imshow(img[j].permute(1, 2, 0).numpy())
            ax.set_xticks([])
            ax.set_yticks([])
            if j == 0:
                ax.set_ylabel(name, fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("soup_root", type=Path)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--images", type=int, default=6)
    ap.add_argument("--title", default="factr pretrain")
    args = ap.parse_args()
    from factr_act.pretrain.soup import load_soup

    args.out_dir.mkdir(parents=True, exist_ok=True)
    images = load_soup(args.soup_root)
    step = max(1, len(images) // args.images)
    picked = images[::step][: args.images]
    print(loss_figure(args.run_dir / "loss.json", args.out_dir / "pretrain_loss.png", args.title))
    print(reconstruction_figure(args.run_dir / "mae.pt", picked, args.out_dir / "pretrain_reconstruction.png"))
    # the held-out loss of the trained weights against the same network untrained: one JSON line
    print(json.dumps({"heldout_images": int(len(images)),
                      "heldout_loss": round(heldout_loss(args.run_dir / "mae.pt", images), 4),
                      "untrained_loss": round(heldout_loss(args.run_dir / "mae.pt", images, trained=False), 4)}))


if __name__ == "__main__":
    main()
