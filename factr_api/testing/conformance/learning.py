"""Conformance suites for vision encoders and policies (torch is imported only when these run)."""

from __future__ import annotations

import numpy as np


class VisionEncoderConformance:
    """Implement `make()` returning the encoder (a torch module); `image_size` is the input (H, W)."""

    image_size: tuple[int, int] = (64, 64)

    def make(self):  # pragma: no cover
        raise NotImplementedError

    def test_token_shape_matches_declaration(self):
        import torch

        enc = self.make().eval()
        h, w = self.image_size
        out = enc(torch.randn(2, 3, h, w))
        assert tuple(out.shape) == (2, enc.num_tokens(h, w), enc.embed_dim)
        assert torch.isfinite(out).all()

    def test_deterministic_in_eval_and_differentiable(self):
        import torch

        enc = self.make()
        h, w = self.image_size
        x = torch.randn(1, 3, h, w)
        enc.eval()
        torch.testing.assert_close(enc(x), enc(x))
        enc.train()
        x.requires_grad_(True)
        enc(x).sum().backward()
        assert x.grad is not None and torch.isfinite(x.grad).all()


class PolicyConformance:
    """Implement `make_checkpoint(tmp_path)` (a saved checkpoint path), `policy_class`, `observation()`
    (one observation dict as the rollout gives it) and `action_dim`."""

    policy_class = None
    action_dim: int = 7

    def make_checkpoint(self, tmp_path):  # pragma: no cover
        raise NotImplementedError

    def observation(self) -> dict:  # pragma: no cover
        raise NotImplementedError

    def test_load_reset_act(self, tmp_path):
        policy = self.policy_class.load(str(self.make_checkpoint(tmp_path)))
        policy.reset()
        obs = self.observation()
        snapshot = {k: np.array(v, copy=True) for k, v in obs.items()}
        action = np.asarray(policy.act(obs))
        assert action.shape == (self.action_dim,)
        assert np.all(np.isfinite(action))
        for k, v in obs.items():
            np.testing.assert_array_equal(np.asarray(v), snapshot[k], err_msg=f"act() modified {k}")

    def test_reset_makes_rollouts_repeatable(self, tmp_path):
        policy = self.policy_class.load(str(self.make_checkpoint(tmp_path)))
        runs = []
        for _ in range(2):
            policy.reset()
            runs.append([np.asarray(policy.act(self.observation())) for _ in range(3)])
        np.testing.assert_allclose(np.stack(runs[0]), np.stack(runs[1]), rtol=1e-5, atol=1e-6)
