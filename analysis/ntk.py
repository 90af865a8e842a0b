"""The paper's NTK argument (appendix A), checked numerically on a small model.

The appendix argues: blurring the visual input with a Gaussian of scale sigma makes every blurred image tend to
the same vector, so the neural tangent kernel of the vision branch tends to a rank-1 (all-ones-like) matrix; gradient
descent through that branch can then only move the mean prediction, and the input-specific part of the residual
must be fitted by the other modality, the force encoder. This script measures each step of that chain:

1. kernel collapse: for inputs blurred with growing sigma, the kernel of the appendix's linear model
   f(x) = W^T (K_sigma * x) (exactly the Gram matrix of the blurred inputs) and the empirical NTK of a two-layer
   ReLU network of finite width; their eigenvalues, effective rank and top-eigenvalue share, and, for the linear
   model, how close lambda_1 is to the appendix's n * ||phi||^2 and v_1 to the all-ones vector;
2. the share of the learning signal that reaches the force encoder, in a two-branch model (vision MLP on the
   blurred image + force MLP on the joint torque): from the kernel (the force block's share of the NTK once the
   mean direction is removed), and from gradient descent (the share of the squared gradient norm that lands on the
   force encoder over the first steps), together with how much the trained model relies on force (loss increase
   when torques are shuffled) and how it does on unseen images;
3. the curriculum: the same model trained with sigma decayed linearly to 0 (as FACTR does) versus without blur.

Blur is the exact Gaussian on the torus (FFT), so sigma -> infinity leaves each image's mean, as in the appendix
limit. Everything is seeded; runs on a CPU in well under a minute.

    python analysis/ntk.py [--quick] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.func import functional_call, jacrev, vmap

SIGMAS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, math.inf)


# ---------------------------------------------------------------- data -------------------------------------------
def natural_images(n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """Images with a 1/f amplitude spectrum (like natural images) plus a per-image brightness, (n, size, size)."""
    f = np.fft.fftfreq(size)
    radius = np.sqrt(f[:, None] ** 2 + f[None, :] ** 2)
    radius[0, 0] = 1.0
    amplitude = 1.0 / radius
    amplitude[0, 0] = 0.0
    phase = rng.uniform(0, 2 * np.pi, size=(n, size, size))
    spectrum = amplitude * np.exp(1j * phase)
    images = np.real(np.fft.ifft2(spectrum))
    images /= images.std(axis=(1, 2), keepdims=True)
    return images + rng.normal(0.5, 0.2, size=(n, 1, 1))


def blur(images: np.ndarray, sigma: float) -> np.ndarray:
    """Exact periodic Gaussian blur: multiply the spectrum by the Gaussian's Fourier transform. sigma in pixels;
    sigma = inf keeps only the mean (the appendix's limit)."""
    if sigma == 0:
        return images.copy()
    if math.isinf(sigma):
        return np.broadcast_to(images.mean(axis=(-2, -1), keepdims=True), images.shape).copy()
    size = images.shape[-1]
    f = np.fft.fftfreq(size)
    gain = np.exp(-2 * np.pi**2 * sigma**2 * (f[:, None] ** 2 + f[None, :] ** 2))
    return np.real(np.fft.ifft2(np.fft.fft2(images) * gain))


def torque_dataset(n: int, dof: int, rng: np.random.Generator):
    """Joint torques and an action that depends on them nonlinearly (a contact-mode switch): before contact
    (small torque along a direction) the action is one value, in contact another, with smooth transitions."""
    tau = rng.normal(0, 1, size=(n, dof))
    direction = np.linspace(1.0, -1.0, dof) / np.sqrt(np.sum(np.linspace(1.0, -1.0, dof) ** 2))
    contact = tau @ direction
    y = np.tanh(2.0 * contact) + 0.3 * np.sin(tau[:, 0])
    return tau, y[:, None]


# ---------------------------------------------------------------- spectra ----------------------------------------
@dataclass
class Spectrum:
    top_share: float  # lambda_1 / trace
    effective_rank: float  # exp(entropy of lambda / trace) (Roy & Vetterli)
    participation_ratio: float  # trace^2 / sum(lambda^2)
    top_alignment: float  # |cos(v_1, 1/sqrt(n))|
    lambda_1: float


def spectrum(K: np.ndarray) -> Spectrum:
    K = 0.5 * (K + K.T)
    lam, vec = np.linalg.eigh(K)
    lam = np.clip(lam[::-1], 0.0, None)
    top = vec[:, -1]
    trace = lam.sum()
    p = lam / trace
    p = p[p > 0]
    ones = np.ones(len(K)) / np.sqrt(len(K))
    return Spectrum(
        top_share=float(lam[0] / trace),
        effective_rank=float(np.exp(-(p * np.log(p)).sum())),
        participation_ratio=float(trace**2 / (lam**2).sum()),
        top_alignment=float(abs(top @ ones)),
        lambda_1=float(lam[0]),
    )


# ---------------------------------------------------------------- models -----------------------------------------
class TwoLayer(nn.Module):
    """f(x) = a^T relu(W x) / sqrt(width) in the NTK parametrisation (so the kernel has a width limit)."""

    def __init__(self, d_in: int, width: int, d_out: int = 1):
        super().__init__()
        self.W = nn.Parameter(torch.randn(width, d_in))
        self.a = nn.Parameter(torch.randn(d_out, width))
        self.d_in = d_in
        self.width = width

    def forward(self, x):
        h = torch.relu(x @ self.W.T / math.sqrt(self.d_in))
        return h @ self.a.T / math.sqrt(self.width)


class VisionForce(nn.Module):
    """Two branches summed: a vision MLP on the (blurred) image and a force MLP on the joint torque, plus a bias,
    the smallest model with the paper's structure (vision tokens + one force token feeding one head)."""

    def __init__(self, d_image: int, dof: int, width: int):
        super().__init__()
        self.vision = TwoLayer(d_image, width)
        self.force = TwoLayer(dof, width)
        self.bias = nn.Parameter(torch.zeros(1))

    def forward(self, image, tau):
        return self.vision(image) + self.force(tau) + self.bias


def empirical_ntk(model: nn.Module, inputs: tuple, groups: dict[str, list[str]] | None = None):
    """K_ij = <d f(x_i)/d theta, d f(x_j)/d theta> for a scalar-output model, from per-sample Jacobians; with
    `groups` (name -> parameter-name prefixes) also the block of the kernel each group of parameters contributes
    (K = sum of the blocks)."""
    params = {k: v.detach() for k, v in model.named_parameters()}

    def f(p, *single):
        return functional_call(model, p, tuple(s.unsqueeze(0) for s in single)).squeeze()

    jac = vmap(jacrev(f), in_dims=(None,) + (0,) * len(inputs))(params, *inputs)
    flat = {k: j.reshape(j.shape[0], -1) for k, j in jac.items()}
    total = sum(j @ j.T for j in flat.values()).numpy().astype(np.float64)
    if groups is None:
        return total
    blocks = {}
    for name, prefixes in groups.items():
        blocks[name] = sum(j @ j.T for k, j in flat.items() if k.startswith(tuple(prefixes))).numpy()
    return total, blocks


# ---------------------------------------------------------------- experiments ------------------------------------
def kernel_collapse(images: np.ndarray, width: int, seed: int, sigmas=SIGMAS) -> list[dict]:
    n = len(images)
    rows = []
    torch.manual_seed(seed)
    mlp = TwoLayer(images[0].size, width)
    for sigma in sigmas:
        X = blur(images, sigma).reshape(n, -1)
        K_lin = X @ X.T  # the appendix's kernel <K_s * x, K_s * x'>
        limit = blur(images, math.inf).reshape(n, -1)  # phi_i, what each image tends to as sigma -> inf
        m = limit[:, 0]
        lin = spectrum(K_lin)
        K_mlp = empirical_ntk(mlp, (torch.tensor(X, dtype=torch.float32),))
        nn_spec = spectrum(K_mlp)
        rows.append({
            "sigma": sigma,
            # appendix: lambda_1 -> n ||phi||^2 when all phi_i are equal; with per-image brightness m_i the limit
            # kernel is d m m^T, still rank 1, with lambda_1 = sum_i ||phi_i||^2 and v_1 = m / ||m||
            "linear": vars(lin) | {"limit_lambda": float((limit**2).sum()),
                                   "brightness_alignment": float(abs(np.linalg.eigh(K_lin)[1][:, -1] @ m)
                                                                 / np.linalg.norm(m))},
            "mlp": vars(nn_spec),
            "mean_offdiag_cosine": float(_mean_offdiag_cosine(X)),
        })
    return rows


def _mean_offdiag_cosine(X: np.ndarray) -> float:
    norms = np.linalg.norm(X, axis=1, keepdims=True)
    C = (X / norms) @ (X / norms).T
    n = len(X)
    return (C.sum() - np.trace(C)) / (n * (n - 1))


def _centre(n: int) -> np.ndarray:
    return np.eye(n) - np.ones((n, n)) / n


def force_share(images, tau, y, test, width: int, steps: int, lr: float, seed: int, sigmas=SIGMAS) -> list[dict]:
    """For each constant sigma: the force block's share of the centred NTK at initialisation, then plain gradient
    descent (the NTK regime's dynamics) for `steps`, recording the force encoder's share of the squared gradient
    norm over training, how much of the fitted function the force branch carries, and the loss on unseen images."""
    n = len(images)
    P = _centre(n)
    rows = []
    t_tau, t_y = torch.tensor(tau, dtype=torch.float32), torch.tensor(y, dtype=torch.float32)
    for sigma in sigmas:
        torch.manual_seed(seed)
        model = VisionForce(images[0].size, tau.shape[1], width)
        X = torch.tensor(blur(images, sigma).reshape(n, -1), dtype=torch.float32)
        K, blocks = empirical_ntk(model, (X, t_tau), {"vision": ["vision."], "force": ["force."]})
        kernel_share = float(np.trace(P @ blocks["force"] @ P) / np.trace(P @ K @ P))
        result = _train(model, lambda step: X, t_tau, t_y, steps, lr)
        rows.append({"sigma": sigma, "kernel_force_share": kernel_share}
                    | result | _evaluate(model, X, t_tau, t_y, test, sigma=sigma))
    return rows


def _train(model, images_at, tau, y, steps: int, lr: float) -> dict:
    opt = torch.optim.SGD(model.parameters(), lr=lr)
    early = max(1, steps // 10)
    shares = []
    for step in range(steps):
        opt.zero_grad()
        loss = torch.mean((model(images_at(step), tau) - y) ** 2)
        loss.backward()
        gv = sum(float(p.grad.pow(2).sum()) for p in model.vision.parameters())
        gf = sum(float(p.grad.pow(2).sum()) for p in model.force.parameters())
        shares.append(gf / (gv + gf + 1e-30))
        opt.step()
    return {
        "grad_force_share_early": float(np.mean(shares[:early])),
        "grad_force_share_all": float(np.mean(shares)),
        "train_loss": float(loss.detach()),
    }


@torch.no_grad()
def _evaluate(model, X_train, tau, y, test, sigma: float) -> dict:
    """Force share of the fit: of the variance of the model's predictions on the training set, the part the force
    branch carries (the branches add, so this splits cleanly; 0: the model ignores force). Test loss: fresh images
    and torques (a new object), images blurred with `sigma`."""
    v = model.vision(X_train).squeeze(1)
    f = model.force(tau).squeeze(1)
    force_part = float(f.var() / (f.var() + v.var()))
    test_images, test_tau, test_y = test
    Xt = torch.tensor(blur(test_images, sigma).reshape(len(test_images), -1), dtype=torch.float32)
    test_loss = float(torch.mean((model(Xt, torch.tensor(test_tau, dtype=torch.float32))
                                  - torch.tensor(test_y, dtype=torch.float32)) ** 2))
    return {"force_prediction_share": force_part, "test_loss": test_loss}


def curriculum(images, tau, y, test, width: int, steps: int, lr: float, seed: int, sigma0: float) -> list[dict]:
    """No blur vs FACTR's linear decay sigma_n = sigma0 (1 - n/N) (the paper's scheduler, no warm-up) with the
    same seed and steps; the final model always sees sharp images at the end and at evaluation."""
    n = len(images)
    t_tau, t_y = torch.tensor(tau, dtype=torch.float32), torch.tensor(y, dtype=torch.float32)
    sharp = torch.tensor(images.reshape(n, -1), dtype=torch.float32)
    cache: dict[float, torch.Tensor] = {}

    def linear(step):
        s = round(sigma0 * (1 - step / steps), 2)  # quantised so the blurred batch can be cached
        if s not in cache:
            cache[s] = torch.tensor(blur(images, s).reshape(n, -1), dtype=torch.float32)
        return cache[s]

    rows = []
    for name, schedule in (("no curriculum (sigma = 0)", lambda step: sharp), (f"linear {sigma0} -> 0", linear)):
        torch.manual_seed(seed)
        model = VisionForce(images[0].size, tau.shape[1], width)
        result = _train(model, schedule, t_tau, t_y, steps, lr)
        rows.append({"schedule": name} | result | _evaluate(model, sharp, t_tau, t_y, test, sigma=0.0))
    return rows


# ---------------------------------------------------------------- printing ---------------------------------------
def _fmt_sigma(s: float) -> str:
    return "inf" if math.isinf(s) else f"{s:g}"


def print_tables(out: dict, file=sys.stdout) -> None:
    p = lambda *a: print(*a, file=file)  # noqa: E731
    cfg = out["config"]
    p(f"## 1. Kernel collapse (n = {cfg['n']} images of {cfg['size']}x{cfg['size']}, MLP width {cfg['width']})\n")
    p("| sigma | mean cos(x_i, x_j) | linear: lambda_1/tr | linear: eff. rank | linear: lambda_1 / sum ||phi_i||^2 "
      "| linear: cos(v_1, 1) | linear: cos(v_1, m) | MLP NTK: lambda_1/tr | MLP NTK: eff. rank | MLP NTK: cos(v_1, 1) |")
    p("|---|---|---|---|---|---|---|---|---|---|")
    for r in out["kernel_collapse"]:
        lin, mlp = r["linear"], r["mlp"]
        p(f"| {_fmt_sigma(r['sigma'])} | {r['mean_offdiag_cosine']:.3f} | {lin['top_share']:.3f} | "
          f"{lin['effective_rank']:.2f} | {lin['lambda_1'] / lin['limit_lambda']:.3f} | {lin['top_alignment']:.3f} | "
          f"{lin['brightness_alignment']:.3f} | "
          f"{mlp['top_share']:.3f} | {mlp['effective_rank']:.2f} | {mlp['top_alignment']:.3f} |")
    p(f"\n## 2. Learning signal reaching the force encoder (constant sigma, {cfg['steps']} GD steps, lr {cfg['lr']})\n")
    p("| sigma | NTK force share (centred) | grad-norm² force share, first 10% | over all steps | force share "
      "of predictions | train loss | test loss (unseen images, same sigma) |")
    p("|---|---|---|---|---|---|---|")
    for r in out["force_share"]:
        p(f"| {_fmt_sigma(r['sigma'])} | {r['kernel_force_share']:.3f} | {r['grad_force_share_early']:.3f} | "
          f"{r['grad_force_share_all']:.3f} | {r['force_prediction_share']:.3f} | {r['train_loss']:.4f} | "
          f"{r['test_loss']:.4f} |")
    p(f"\n## 3. Curriculum vs none ({cfg['steps']} GD steps, same seed; evaluated on sharp images)\n")
    p("| schedule | grad-norm² force share, first 10% | over all steps | force share of predictions | train loss "
      "| test loss (unseen, sharp) |")
    p("|---|---|---|---|---|---|")
    for r in out["curriculum"]:
        p(f"| {r['schedule']} | {r['grad_force_share_early']:.3f} | {r['grad_force_share_all']:.3f} | "
          f"{r['force_prediction_share']:.3f} | {r['train_loss']:.4f} | {r['test_loss']:.4f} |")


def run(n: int = 96, size: int = 16, dof: int = 7, width: int = 512, steps: int = 400, lr: float = 0.5,
        seed: int = 0, sigma0: float = 8.0) -> dict:
    torch.set_num_threads(1)  # small matrices; threads only contend on a shared machine
    rng = np.random.default_rng(seed)
    images = natural_images(n, size, rng)
    tau, y = torque_dataset(n, dof, rng)
    test_images = natural_images(n, size, rng)
    test_tau, test_y = torque_dataset(n, dof, rng)
    test = (test_images, test_tau, test_y)
    return {
        "config": {"n": n, "size": size, "dof": dof, "width": width, "steps": steps, "lr": lr, "seed": seed,
                   "sigma0": sigma0, "torch": torch.__version__, "numpy": np.__version__},
        "kernel_collapse": kernel_collapse(images, width, seed),
        "force_share": force_share(images, tau, y, test, width, steps, lr, seed),
        "curriculum": curriculum(images, tau, y, test, width, steps, lr, seed, sigma0),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller problem (for tests)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    kwargs = dict(n=32, width=128, steps=100) if args.quick else {}
    out = run(seed=args.seed, **kwargs)
    print_tables(out)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2, default=lambda v: "inf" if v == math.inf else v)
    return 0


if __name__ == "__main__":
    sys.exit(main())
