"""Adam for the trainers' small networks: torch's own update, without the optimiser object's overhead per call.

An update of a 4-64-1 network is a few microseconds of arithmetic, and REINFORCE
makes one per episode of about 40 steps. ``torch.optim.Adam.step`` spends far
longer than that on bookkeeping (its parameter groups, the lazy state, the
profiler's record, the grad mode), once per update. ``Adam`` here keeps the same
state as torch's (per parameter, from its first gradient on: the step count, a
0-d float tensor, and the two moment estimates) and calls the function that
``torch.optim.Adam.step`` calls, ``torch.optim.adam.adam``, with the same
arguments. The parameters therefore move exactly as with
``torch.optim.Adam(params, lr, betas, eps)``, bit for bit
(``tests/test_optim.py`` checks it over many steps, with parameters that miss a
gradient now and then). Constructing a process's first ``torch.optim.Adam`` also
imports ``torch._dynamo``, a matter of seconds; this ``Adam`` does not, so a
worker process that only trains REINFORCE or the actor-critic never pays it.
It has the two methods the trainers use, ``zero_grad()``
(the gradients set to None, torch's default) and ``step()``; no weight decay,
amsgrad or parameter groups.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch
from torch.optim.adam import adam


class Adam:
    """``torch.optim.Adam(params, lr, betas, eps)``'s update, bit for bit (module docstring)."""

    def __init__(self, params: Iterable[torch.Tensor], lr: float = 1e-3, betas: tuple[float, float] = (0.9, 0.999),
                 eps: float = 1e-8) -> None:
        self.params = list(params)
        if not self.params:
            raise ValueError("Adam got an empty parameter list")
        if not lr > 0:
            raise ValueError(f"lr must be positive, got {lr!r}")
        if not (0.0 <= betas[0] < 1.0 and 0.0 <= betas[1] < 1.0):
            raise ValueError(f"betas must each be in [0, 1), got {betas!r}")
        if not eps >= 0:
            raise ValueError(f"eps must be >= 0, got {eps!r}")
        for p in self.params:
            if not isinstance(p, torch.Tensor) or not p.requires_grad or torch.is_complex(p):
                raise TypeError("Adam takes real tensors that require grad (a module's parameters())")
        self.lr, self.betas, self.eps = float(lr), betas, float(eps)
        self.state: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None] = [None] * len(self.params)
        """Per parameter: (step, exp_avg, exp_avg_sq), None until its first gradient (as torch's lazy state)."""

    def zero_grad(self) -> None:
        """Set every parameter's gradient to None (``torch.optim.Optimizer.zero_grad``'s default)."""
        for p in self.params:
            p.grad = None

    def step(self) -> None:
        """One Adam update of every parameter that has a gradient (the others and their state are left as they are)."""
        params, grads, exp_avgs, exp_avg_sqs, steps = [], [], [], [], []
        for i, p in enumerate(self.params):
            if p.grad is None:
                continue
            state = self.state[i]
            if state is None:  # torch's lazy initialisation: a 0-d step count on the CPU, zero moments
                state = self.state[i] = (torch.tensor(0.0), torch.zeros_like(p, memory_format=torch.preserve_format),
                                         torch.zeros_like(p, memory_format=torch.preserve_format))
            params.append(p)
            grads.append(p.grad)
            steps.append(state[0])
            exp_avgs.append(state[1])
            exp_avg_sqs.append(state[2])
        if not params:
            return
        with torch.no_grad():
            adam(params, grads, exp_avgs, exp_avg_sqs, [], steps, foreach=False, capturable=False, differentiable=False,
                 fused=None, grad_scale=None, found_inf=None, has_complex=False, decoupled_weight_decay=False,
                 amsgrad=False, beta1=self.betas[0], beta2=self.betas[1], lr=self.lr, weight_decay=0.0, eps=self.eps,
                 maximize=False)
