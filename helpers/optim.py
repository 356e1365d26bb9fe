"""Adam for the trainers' small networks: torch's own update, without the optimiser object's overhead per call.

An update of a 4-64-1 network is a few microseconds of arithmetic, and REINFORCE
makes one per episode of about 40 steps. ``torch.optim.Adam.step`` spends far
longer than that on bookkeeping: its parameter groups, the lazy state, the
profiler's record, the grad mode, and per parameter a 0-d tensor for the step
count, incremented and read back (``.item()``) by two more torch calls. ``Adam``
here keeps the same per-parameter state from its first gradient on, with the
step count as a Python int, and makes the tensor operations of torch's
single-tensor Adam (``torch.optim.adam._single_tensor_adam``, the one
``torch.optim.Adam`` runs on the CPU) in the same order with the same numbers:
``lerp_``, ``mul_``, ``addcmul_``, then ``sqrt``, the division by the bias
correction, ``add_(eps)`` and ``addcdiv_``. The parameters therefore move exactly
as with ``torch.optim.Adam(params, lr, betas, eps)``, bit for bit
(``tests/test_optim.py`` checks it over many steps, with parameters that miss a
gradient now and then), as long as the step count stays below 2**24, where
torch's float32 count stops counting. Constructing a process's first
``torch.optim.Adam`` also imports ``torch._dynamo``, a matter of seconds; this
``Adam`` does not, so a worker process that only trains REINFORCE or the
actor-critic never pays it. It has the two methods the trainers use,
``zero_grad()`` (the gradients set to None, torch's default) and ``step()``; no
weight decay, amsgrad or parameter groups.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch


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
        self.lr, self.betas, self.eps = float(lr), (float(betas[0]), float(betas[1])), float(eps)
        self.state: list[list | None] = [None] * len(self.params)
        """Per parameter: [step count, exp_avg, exp_avg_sq], None until its first gradient (as torch's lazy state)."""

    def zero_grad(self) -> None:
        """Set every parameter's gradient to None (``torch.optim.Optimizer.zero_grad``'s default)."""
        for p in self.params:
            p.grad = None

    def step(self) -> None:
        """One Adam update of every parameter that has a gradient (the others and their state are left as they are):
        ``_single_tensor_adam``'s lines for amsgrad, weight decay and maximize off, the step count a Python int."""
        beta1, beta2 = self.betas
        lr, eps = self.lr, self.eps
        with torch.no_grad():
            for i, param in enumerate(self.params):
                grad = param.grad
                if grad is None:
                    continue
                state = self.state[i]
                if state is None:  # torch's lazy initialisation: step 0, zero moments
                    state = self.state[i] = [0, torch.zeros_like(param, memory_format=torch.preserve_format),
                                             torch.zeros_like(param, memory_format=torch.preserve_format)]
                state[0] += 1
                step, exp_avg, exp_avg_sq = state
                exp_avg.lerp_(grad, 1 - beta1)
                exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
                bias_correction1 = 1 - beta1**step  # beta ** int and beta ** float: the same pow in CPython
                bias_correction2 = 1 - beta2**step
                step_size = lr / bias_correction1
                bias_correction2_sqrt = bias_correction2**0.5
                denom = (exp_avg_sq.sqrt() / bias_correction2_sqrt).add_(eps)
                param.addcdiv_(exp_avg, denom, value=-step_size)
