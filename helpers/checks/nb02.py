"""Hidden cases of notebook 02 (REINFORCE).

Two exercises, each with a reference and a list of cases:

* ``discounted_returns(rewards, gamma) -> np.ndarray``: the returns-to-go
  ``G_t = sum_{k>=t} gamma^(k-t) r_k`` of one episode, shape ``(T,)``, a numpy
  array of floats (a list is refused: the notebook goes on to compute
  ``G - b`` and ``G.mean()``). Reference: ``helpers.returns.discounted_returns``.
* ``reinforce_loss(log_probs, returns, baseline, b=20.0, values=None)``: the
  course's loss ``-(1/T) sum_t w_t log pi(A_t|S_t)`` as a 0-d torch tensor,
  with ``w_t`` the return (``'none'``), ``G_t - b`` (``'constant'``), the
  normalised return (``'normalised'``; np.std's and torch's default std are
  both accepted) or ``G_t - V(S_t)`` with ``V`` detached (``'value'``).
  Reference: ``helpers.reinforce.reinforce_loss``.

When an answer is wrong, the case recomputes the usual slips (an off-by-one in
the discount, a forward instead of a backward sum, a flipped sign, a sum for
the mean, half of the normalisation, a critic that is not detached...) and
names the one the answer matches, in one line.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from helpers.checks import Case, compare
from helpers.reinforce import reinforce_loss as reference_reinforce_loss
from helpers.returns import discounted_returns as reference_discounted_returns

__all__ = [
    "DISCOUNTED_RETURNS_CASES",
    "REINFORCE_LOSS_CASES",
    "reference_discounted_returns",
    "reference_reinforce_loss",
]

ATOL, RTOL = 1e-6, 1e-5


def _close(a: np.ndarray, b: np.ndarray, atol: float = ATOL, rtol: float = RTOL) -> bool:
    return a.shape == b.shape and bool(np.allclose(a, b, atol=atol, rtol=rtol))


# ------------------------------------------------------ 1. discounted returns
def _returns_slips(r: np.ndarray, gamma: float) -> dict[str, np.ndarray]:
    """What the usual slips return for rewards ``r`` and discount ``gamma``, each with its hint."""
    T = len(r)
    ref = reference_discounted_returns(r, gamma)
    t = np.arange(T)
    k_minus_t = t[None, :] - t[:, None]  # [t, k] -> k - t
    later = k_minus_t >= 0
    earlier = k_minus_t <= 0
    slips: dict[str, np.ndarray] = {
        "off by one in the discount: G_t = r_t + gamma r_{t+1} + ..., the first reward r_t is not discounted "
        "(gamma^(k-t), not gamma^(k-t+1))": gamma * ref,
        "no discount: G_t = r_t + gamma G_{t+1}, multiply the future return by gamma at each step back": np.cumsum(
            r[::-1]
        )[::-1],
        "gamma multiplies the reward instead of the future return: G_t = r_t + gamma * G_{t+1}, not "
        "gamma * r_t + G_{t+1}": gamma * np.cumsum(r[::-1])[::-1],
        "right numbers in reverse order: you built G backwards (G_{T-1} first) and did not reverse it at the "
        "end": ref[::-1].copy(),
        "the discount is counted from the start of the episode (gamma^k); the return-to-go discounts from t, "
        "gamma^(k-t)": (np.where(later, gamma ** np.maximum(t, 0)[None, :], 0.0) * r[None, :]).sum(1),
        "the discount is counted from the end of the episode: the nearest reward r_t has gamma^0, later rewards "
        "more powers of gamma": (np.where(later, gamma ** (T - 1 - t)[None, :], 0.0) * r[None, :]).sum(1),
        "you summed from the START of the episode up to t: G_t sums the rewards from t to the END, so loop "
        "backwards": (np.where(earlier, gamma ** np.abs(k_minus_t).astype(float), 0.0) * r[None, :]).sum(1),
        "you summed from the START of the episode up to t (with gamma^k): G_t sums the rewards from t to the END, "
        "so loop backwards": (np.where(earlier, gamma ** t.astype(float)[None, :], 0.0) * r[None, :]).sum(1),
        "every entry is G_0: each G_t restarts at step t and only sums the rewards from t on": np.full(T, ref[0])
        if T
        else ref,
    }
    for hard in (0.98, 0.99, 0.9):
        if abs(hard - gamma) > 1e-9:
            slips[f"the result ignores the gamma argument (it looks like gamma = {hard} was written in)"] = (
                reference_discounted_returns(r, hard)
            )
    return slips


def _diagnose_returns(fn: Callable[..., object], rewards: object, gamma: float, where: str) -> str | None:
    r = np.asarray(rewards, dtype=np.float64)
    want = reference_discounted_returns(r, gamma)
    got = fn(list(rewards) if isinstance(rewards, list) else np.array(rewards), gamma)  # a copy per call
    if got is None:
        return "discounted_returns returned None: return the array of returns G_t"
    if isinstance(got, torch.Tensor):
        return "return a numpy array, not a torch tensor (np.array(...) or np.zeros(T) and fill it)"
    if np.isscalar(got) or (isinstance(got, np.ndarray) and got.size == 1 and len(r) > 1):
        value = float(np.asarray(got).reshape(-1)[0])
        if np.isclose(value, want[0], atol=ATOL, rtol=RTOL):
            return (
                "you returned only G_0, the return of the whole episode: return G_t for every step t, "
                f"an array of shape ({len(r)},)"
            )
        return f"discounted_returns returned one number, expected an array of shape ({len(r)},) {where}"
    if isinstance(got, (list, tuple)):
        return (
            "return a numpy array (np.array(...)), not a Python list: the next cells compute G - b and "
            "G.mean() on it"
        )
    if not isinstance(got, np.ndarray):
        return f"discounted_returns should return a numpy array, got {type(got).__name__}"
    if got.shape != want.shape:
        return f"discounted_returns returned shape {got.shape}, expected ({len(r)},): one G_t per step {where}"
    if not np.issubdtype(got.dtype, np.floating):
        return (
            f"your array has dtype {got.dtype}, so the discounted returns were rounded to whole numbers: create "
            "it with a float dtype (np.zeros(len(rewards)), not np.zeros_like(rewards) of integer rewards)"
        )
    got64 = got.astype(np.float64)
    if not np.all(np.isfinite(got64)):
        return f"discounted_returns returned NaN or infinity {where}"
    if _close(got64, want):
        return None
    for hint, value in _returns_slips(r, gamma).items():
        if _close(got64, value) and not _close(value, want):
            return hint
    return compare(got64, want, f"G {where}")


def _returns_case(rewards: object, gamma: float, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | None:
        return _diagnose_returns(fn, rewards, gamma, where)

    case.__name__ = f"case_returns_{where.replace(' ', '_')}"
    return case


def case_returns_input_not_changed(fn: Callable[..., object]) -> str | None:
    """The rewards passed in must not be modified in place."""
    r = np.array([1.0, 0.5, 2.0, 1.0])
    before = r.copy()
    fn(r, 0.9)
    if not np.array_equal(r, before):
        return (
            "discounted_returns changed the rewards it was given (e.g. rewards[t] += gamma * rewards[t+1]): "
            "write the returns into a new array"
        )
    return None


def case_returns_one_step(fn: Callable[..., object]) -> str | None:
    """A one-step episode: G_0 = r_0."""
    got = fn(np.array([5.0]), 0.9)
    if isinstance(got, np.ndarray) and got.shape == (1,) and np.issubdtype(got.dtype, np.floating):
        return None if np.isclose(got[0], 5.0) else f"for the one-step episode [5.0] G should be [5.0], got {got}"
    return _diagnose_returns(fn, np.array([5.0]), 0.9, "for the one-step episode [5.0]")


_RNG = np.random.default_rng(2023)
_RANDOM_REWARDS = np.round(_RNG.normal(0.0, 2.0, size=12), 3)

DISCOUNTED_RETURNS_CASES: list[Case] = [
    _returns_case(np.array([1.0, 2.0, 3.0]), 0.5, "for rewards [1, 2, 3] with gamma = 0.5"),
    case_returns_input_not_changed,
    _returns_case(np.ones(30), 0.98, "for a 30-step CartPole episode (reward 1 per step) with gamma = 0.98"),
    _returns_case(_RANDOM_REWARDS, 0.9, "for 12 random rewards (some negative) with gamma = 0.9"),
    _returns_case([1, 0, 2, 1], 0.5, "for rewards given as a list of ints [1, 0, 2, 1] with gamma = 0.5"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 0.0, "with gamma = 0 (G_t = r_t)"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 1.0, "with gamma = 1 (G_t = the sum of the rewards from t on)"),
    case_returns_one_step,
]


# ------------------------------------------------------------ 2. the loss
LOSS_BASELINES = ("none", "constant", "normalised", "value")


def _weights(G: np.ndarray, baseline: str, b: float, v: np.ndarray | None, unbiased: bool = False) -> np.ndarray:
    if baseline == "none":
        return G
    if baseline == "constant":
        return G - b
    if baseline == "normalised":
        return (G - G.mean()) / (G.std(ddof=1 if unbiased else 0) + 1e-8)
    assert v is not None
    return G - v


def _loss_slips(
    G: np.ndarray, lp: np.ndarray, baseline: str, b: float, v: np.ndarray | None
) -> list[tuple[str, float]]:
    """The loss values of the usual slips, each with its hint (a hint may come twice, for both stds)."""
    T = len(G)
    w = _weights(G, baseline, b, v)

    def loss(weights: np.ndarray) -> float:
        return float(-(lp * weights).mean())

    slips: list[tuple[str, float]] = [
        ("the sign is flipped: gradient DEScent must raise log pi of actions with a positive weight, so "
         "loss = -mean_t(w_t log pi_t)", -loss(w)),
        ("you summed over the steps; the course's loss is the MEAN over the episode's steps (.mean(), or divide "
         "by T)", T * loss(w)),
        ("you summed over the steps (the course takes the mean) and the sign is flipped: "
         "loss = -mean_t(w_t log pi_t)", -T * loss(w)),
    ]
    std = G.std()
    if baseline == "none":
        slips += [
            ("baseline='none' uses the returns as they are, w_t = G_t: nothing is subtracted", loss(G - b)),
            ("baseline='none' uses the returns as they are, w_t = G_t: no normalisation",
             loss(_weights(G, "normalised", b, v))),
        ]
    elif baseline == "constant":
        slips += [
            ("the baseline was not subtracted: for baseline='constant', w_t = G_t - b", loss(G)),
            ("you added the baseline: w_t = G_t - b, not G_t + b", loss(G + b)),
            ("the weight has the wrong sign: w_t = G_t - b, not b - G_t", loss(b - G)),
            ("baseline='constant' subtracts b only; it does not normalise", loss((G - b) / std)),
        ]
        if abs(b - 20.0) > 1e-9:
            slips.append((f"you used b = 20, not the argument b (= {b:g} here)", loss(G - 20.0)))
    elif baseline == "normalised":
        slips.append(("the returns were not normalised: w_t = (G_t - mean G) / std G", loss(G)))
        for ddof in (0, 1):  # np.std's and torch's default
            slips += [
                ("you divided by the std but did not subtract the mean: w_t = (G_t - mean G) / std G",
                 loss(G / G.std(ddof=ddof))),
                ("divide by the standard deviation, not the variance: w_t = (G_t - mean G) / std G",
                 loss((G - G.mean()) / G.var(ddof=ddof))),
            ]
        slips += [
            ("you subtracted the mean but did not divide by the std: w_t = (G_t - mean G) / std G",
             loss(G - G.mean())),
            ("normalised returns subtract the episode's mean, not b: w_t = (G_t - mean G) / std G",
             loss((G - b) / std)),
        ]
    else:
        assert v is not None
        slips += [
            ("the values were not subtracted: for baseline='value', w_t = G_t - V(S_t)", loss(G)),
            ("baseline='value' subtracts the values V(S_t), not the constant b", loss(G - b)),
            ("the weight has the wrong sign: w_t = G_t - V(S_t), not V(S_t) - G_t", loss(v - G)),
            ("you added the values: w_t = G_t - V(S_t)", loss(G + v)),
        ]
    return slips


def _episode(seed: int, T: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """log pi (T,) float32 like the policy's, returns G (T,) float64 like the notebook's, values (T,) float32."""
    g = torch.Generator().manual_seed(seed)
    rewards = np.ones(T) if seed % 2 == 0 else np.round(np.random.default_rng(seed).uniform(0.0, 2.0, T), 3)
    G = torch.as_tensor(reference_discounted_returns(rewards, 0.98), dtype=torch.float64)
    log_probs = -1.6 - torch.rand(T, generator=g)  # log N(a; mu, 5) is about -1.6 at a = mu
    values = (G + 4.0 * torch.randn(T, generator=g, dtype=torch.float64)).float()
    return log_probs, G, values


def _diagnose_loss(fn: Callable[..., object], baseline: str, b: float, seed: int, T: int, where: str) -> str | None:
    lp0, G0, v0 = _episode(seed, T)
    log_probs = lp0.clone().requires_grad_(True)
    returns = G0.clone()
    values = v0.clone().requires_grad_(True) if baseline == "value" else None
    got = fn(log_probs, returns, baseline, b=b, values=values)

    if got is None:
        return "reinforce_loss returned None: return the loss, a 0-d torch tensor"
    if not isinstance(got, torch.Tensor):
        return (
            f"reinforce_loss returned a {type(got).__name__}: return the torch tensor itself (no .item(), no "
            "numpy), so that loss.backward() can reach the policy"
        )
    if not torch.equal(returns, G0):
        return (
            "reinforce_loss changed the returns it was given (e.g. returns -= b works in place): compute the "
            "weights into a new tensor, w = returns - b"
        )
    if got.numel() != 1:
        return (
            f"the loss has shape {tuple(got.shape)}: reduce it to one number with .mean() over the steps "
            "(the course's loss is the mean)"
        )
    if not got.requires_grad:
        return (
            "no gradient reaches log_probs: keep the loss a torch expression of log_probs (no .detach(), .item() "
            "or numpy on them)"
        )
    lp_np, G_np = lp0.numpy().astype(np.float64), G0.numpy()
    v_np = v0.numpy().astype(np.float64) if baseline == "value" else None
    value = float(got.detach().double().reshape(()))
    wants = [float(reference_reinforce_loss(lp0.double(), G0, baseline, b, v0))]
    if baseline == "normalised":  # torch's default std (n - 1) is a fine normalisation too
        wants.append(float(-(lp_np * _weights(G_np, baseline, b, v_np, unbiased=True)).mean()))
    if not any(np.isclose(value, w, atol=1e-5, rtol=1e-4) for w in wants):
        for hint, slip in _loss_slips(G_np, lp_np, baseline, b, v_np):
            if np.isclose(value, slip, atol=1e-5, rtol=1e-4) and not np.isclose(slip, wants[0], rtol=1e-4):
                return hint
        return f"the loss is wrong {where}: got {value:.6g}, expected {wants[0]:.6g}"

    inputs = (log_probs, values) if values is not None else (log_probs,)
    grads = torch.autograd.grad(got.reshape(()), inputs, allow_unused=True)
    if grads[0] is None:
        return "no gradient reaches log_probs: keep the loss a torch expression of log_probs"
    w = _weights(G_np, baseline, b, v_np, unbiased=len(wants) > 1 and np.isclose(value, wants[1], rtol=1e-4))
    hint = compare(grads[0], -w / T, f"the gradient of your loss with respect to log_probs {where}", 1e-6, 1e-3)
    if hint:
        return hint + " (it should be -w_t / T: the weights are constants)"
    if values is not None and grads[1] is not None and bool(grads[1].abs().max() > 0):
        return (
            "the policy's loss sends a gradient into the values V(S_t): use values.detach(), so that the "
            "critic learns only from its own loss (G_t - V(S_t))^2"
        )
    return None


def _loss_case(baseline: str, b: float, seed: int, T: int) -> Case:
    where = f"for baseline={baseline!r}" + (f" with b = {b:g}" if baseline == "constant" else "") + f", T = {T}"

    def case(fn: Callable[..., object]) -> str | None:
        return _diagnose_loss(fn, baseline, b, seed, T, where)

    case.__name__ = f"case_loss_{baseline}_{seed}"
    return case


def case_loss_unknown_baseline(fn: Callable[..., object]) -> str | None:
    """A misspelt baseline must raise, not fall through to some other variant."""
    lp, G, _ = _episode(0, 5)
    try:
        fn(lp.clone().requires_grad_(True), G.clone(), "normalized", b=20.0, values=None)
    except Exception:  # noqa: BLE001 - any error stops a typo; a ValueError says best why
        return None
    return (
        "reinforce_loss accepted baseline='normalized' (with a z): raise a ValueError for a name it does not "
        "know, so that a typo cannot silently train another variant"
    )


REINFORCE_LOSS_CASES: list[Case] = [
    _loss_case("none", 20.0, 0, 40),
    _loss_case("constant", 20.0, 2, 40),
    _loss_case("constant", 10.0, 3, 25),
    _loss_case("normalised", 20.0, 4, 40),
    _loss_case("normalised", 20.0, 5, 17),
    _loss_case("value", 20.0, 6, 40),
    _loss_case("value", 20.0, 7, 12),
    case_loss_unknown_baseline,
]
