"""The operator is never applied outside training (the reference code blurred at deployment)."""

import pytest

torch = pytest.importorskip("torch")

from factr_curriculum.config import BlurOperatorConfig, DownsampleOperatorConfig  # noqa: E402
from factr_curriculum.operators import BlurOperator, DownsampleOperator  # noqa: E402

OPERATORS = [
    BlurOperator(BlurOperatorConfig(space="pixel")),
    BlurOperator(BlurOperatorConfig(space="latent", axis="tokens")),
    DownsampleOperator(DownsampleOperatorConfig(space="pixel")),
    DownsampleOperator(DownsampleOperatorConfig(space="latent", axis="features")),
]


class TinyPolicy(torch.nn.Module):
    """Calls the operator the way the ACT policy does: op(x, sigma, training=self.training)."""

    def __init__(self, op, sigma):
        super().__init__()
        self.op, self.sigma = op, sigma
        self.head = torch.nn.Linear(8, 2)
        self.seen = None

    def forward(self, x):
        x = self.op(x, self.sigma, training=self.training)
        self.seen = x
        return self.head(x.flatten(1)[:, :8])


def _input(op):
    g = torch.Generator().manual_seed(5)
    return torch.rand((2, 3, 8, 8) if op.space == "pixel" else (2, 6, 8), generator=g)


@pytest.mark.parametrize("op", OPERATORS, ids=repr)
@pytest.mark.parametrize("sigma", [0.5, 3.0, 25.0, 1e9])
def test_training_false_returns_the_identical_input(op, sigma):
    x = _input(op)
    assert op(x, sigma, training=False) is x


@pytest.mark.parametrize("op", OPERATORS, ids=repr)
def test_a_policy_in_eval_mode_sees_the_clean_input(op):
    policy = TinyPolicy(op, sigma=4.0)
    x = _input(op)
    policy.train()
    policy(x)
    assert not torch.equal(policy.seen, x)  # the curriculum acts while training
    policy.eval()
    with torch.no_grad():
        out = policy(x)
    assert policy.seen is x
    torch.testing.assert_close(out, policy.head(x.flatten(1)[:, :8]))


@pytest.mark.parametrize("op", OPERATORS, ids=repr)
def test_truthy_non_bool_training_flags_follow_python_truth(op):
    x = _input(op)
    assert op(x, 3.0, training=0) is x
    assert op(x, 3.0, training=None) is x
