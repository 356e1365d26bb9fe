"""helpers.optim.Adam moves the parameters exactly as torch.optim.Adam does."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from helpers.optim import Adam
from helpers.policies import GaussianPolicy, NumpyMLP, ValueBaseline, mlp
from helpers.reinforce import grad_norm


def _twins(seed: int) -> tuple[torch.nn.Module, torch.nn.Module]:
    torch.manual_seed(seed)
    a = GaussianPolicy(learn_sigma=True)
    return a, copy.deepcopy(a)


@pytest.mark.parametrize("kwargs", [{"lr": 5e-3}, {"lr": 1e-3, "betas": (0.8, 0.99), "eps": 1e-6}],
                         ids=["defaults", "other-betas"])
def test_adam_is_torchs_adam_bit_for_bit(kwargs):
    """200 steps on gradients of many scales, some parameters missing their gradient now and then (their state
    must wait, as torch's does): every parameter equal to torch.optim.Adam's, bit for bit."""
    ours, theirs = _twins(3)
    opt, ref = Adam(ours.parameters(), **kwargs), torch.optim.Adam(theirs.parameters(), **kwargs)
    rng = np.random.default_rng(0)
    start = [p.detach().clone() for p in ours.parameters()]
    for step in range(200):
        opt.zero_grad()
        ref.zero_grad()
        for i, (p, q) in enumerate(zip(ours.parameters(), theirs.parameters(), strict=True)):
            if step < 5 * i or rng.random() < 0.2:  # parameter i gets its first gradient at step 5 i, then skips some
                continue
            g = torch.randn_like(p) * float(10 ** rng.uniform(-6, 2))
            p.grad, q.grad = g.clone(), g.clone()
        opt.step()
        ref.step()
    for p, q, p0 in zip(ours.parameters(), theirs.parameters(), start, strict=True):
        assert torch.equal(p, q)
        assert not torch.equal(p, p0)  # they moved: the comparison can fail


def test_adam_trains_a_network_as_torchs_does():
    """A regression loss, backward and step: the losses of 50 steps equal torch.optim.Adam's."""
    torch.manual_seed(1)
    net = ValueBaseline(4)
    twin = copy.deepcopy(net)
    x, y = torch.randn(32, 4), torch.randn(32)
    opt, ref = Adam(net.parameters(), lr=1e-2), torch.optim.Adam(twin.parameters(), lr=1e-2)
    losses = []
    for model, o in ((net, opt), (twin, ref)):
        seq = []
        for _ in range(50):
            loss = ((model(x) - y) ** 2).mean()
            o.zero_grad()
            loss.backward()
            o.step()
            seq.append(loss.item())
        losses.append(seq)
    assert losses[0] == losses[1] and losses[0][-1] < losses[0][0]


def test_adam_zero_grad_and_lazy_state():
    p = torch.nn.Parameter(torch.ones(3))
    q = torch.nn.Parameter(torch.ones(2))
    opt = Adam([p, q], lr=0.1)
    p.grad = torch.ones(3)
    opt.step()
    assert opt.state[0] is not None and opt.state[1] is None  # q had no gradient: no state, not moved
    assert torch.equal(q.detach(), torch.ones(2)) and not torch.equal(p.detach(), torch.ones(3))
    opt.zero_grad()
    assert p.grad is None and q.grad is None
    opt.step()  # no gradient at all: nothing moves
    assert opt.state[0][0] == 1  # the step count did not move either


def test_adam_bad_input():
    net = mlp(4, 8, 1)
    with pytest.raises(ValueError, match="lr must be positive"):
        Adam(net.parameters(), lr=0.0)
    with pytest.raises(ValueError, match="betas"):
        Adam(net.parameters(), betas=(0.9, 1.0))
    with pytest.raises(ValueError, match="eps"):
        Adam(net.parameters(), eps=-1.0)
    with pytest.raises(ValueError, match="empty"):
        Adam([])
    with pytest.raises(TypeError, match="require grad"):
        Adam([torch.ones(3)])


def test_grad_norm_is_the_plain_formula_bit_for_bit():
    """The float32 additions in numpy, the square root in torch: torch.sqrt(sum((g**2).sum() ...)), bit for bit."""
    torch.manual_seed(2)
    policy = GaussianPolicy(learn_sigma=True)
    for trial in range(300):
        for p in policy.parameters():
            p.grad = torch.randn_like(p) * float(10 ** np.random.default_rng(trial).uniform(-4, 3))
        want = float(torch.sqrt(sum((p.grad**2).sum() for p in policy.parameters())))
        assert grad_norm(policy) == want
    policy.log_sigma.grad = None  # a parameter without gradient is left out
    assert grad_norm(policy) == float(torch.sqrt(sum((p.grad**2).sum() for p in policy.mean_net.parameters())))
    policy.zero_grad()
    with pytest.raises(ValueError, match="no parameter has a gradient"):
        grad_norm(policy)


def test_numpy_copy_follows_a_parameter_whose_memory_moved():
    """refresh reads the weights through views of the parameters' memory; after ``param.data = ...`` it reads the
    new memory, not the old."""
    torch.manual_seed(4)
    net = mlp(4, 8, 1)
    copy_ = NumpyMLP(net)
    x = np.arange(4.0)
    copy_.refresh()  # the views are made here
    net[2].bias.data = torch.full((1,), 3.0)  # new memory
    net[0].weight.data = torch.zeros(8, 4)
    copy_.refresh()
    assert copy_(x).tolist() == [3.0]  # zero weights: the output is the new bias
    with torch.no_grad():
        net[2].bias += 1.0  # in place, in the new memory
    copy_.refresh()
    assert copy_(x).tolist() == [4.0]


def test_training_does_not_import_dynamo():
    """torch.optim.Adam's first construction imports torch._dynamo (seconds); train and the actor-critic, which
    use helpers.optim.Adam, never do: checked in a fresh interpreter, against torch.optim.Adam, which does."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from helpers.reinforce import ReinforceConfig, train\n"
        "from helpers.actor_critic import ActorCriticConfig, train as train_ac\n"
        "train(ReinforceConfig(baseline='value', episodes=2, test_episodes=1), 0)\n"
        "train_ac(ActorCriticConfig(total_steps=64, eval_every=32, eval_episodes=1, test_episodes=1), 0)\n"
        "print('torch._dynamo' in sys.modules)\n"
        "import torch\n"
        "torch.optim.Adam([torch.nn.Parameter(torch.ones(1))])\n"
        "print('torch._dynamo' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout.split() == ["False", "True"]  # the second line shows the test can fail
