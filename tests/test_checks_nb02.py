"""The checks of notebook 02's exercises accept right answers and reject the usual slips with the right hint."""

from __future__ import annotations

import nbformat
import numpy as np
import pytest
import torch
from hint_levels import code_free, in_three_steps

from helpers.checks import evaluate
from helpers.checks.nb02 import (
    DISCOUNTED_RETURNS_CASES,
    NORMALISE_RETURNS_CASES,
    NORMALISE_RETURNS_INPUTS,
    REINFORCE_LOSS_CASES,
    reference_discounted_returns,
    reference_normalise_returns,
    reference_reinforce_loss,
)
from helpers.config import REPO_ROOT
from helpers.reinforce import episode_weights
from helpers.returns import discounted_returns, normalise


def verdict_returns(fn):
    return evaluate("discounted_returns", fn, DISCOUNTED_RETURNS_CASES)


def verdict_loss(fn):
    return evaluate("reinforce_loss", fn, REINFORCE_LOSS_CASES)


def verdict_normalise(fn):
    return evaluate("normalise_returns", fn, NORMALISE_RETURNS_CASES)


# ------------------------------------------------------------ discounted returns
def backward_loop(rewards, gamma):
    """A student's right answer: the backward recursion G_t = r_t + gamma G_{t+1}."""
    G = np.zeros(len(rewards))
    g = 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        G[t] = g
    return G


def vectorised(rewards, gamma):
    """Another right answer: discount matrix times rewards, in float32."""
    r = np.asarray(rewards, dtype=np.float32)
    t = np.arange(len(r))
    d = np.where(t[None, :] >= t[:, None], gamma ** (t[None, :] - t[:, None]).clip(0), 0.0)
    return (d @ r).astype(np.float32)


def list_answer(rewards, gamma):
    return list(backward_loop(rewards, gamma))


def off_by_one(rewards, gamma):
    G, g = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        g = gamma * (rewards[t] + g)
        G[t] = g
    return G


def forward_sum(rewards, gamma):
    """Forgot to go backwards: accumulates from the start of the episode."""
    G, g = np.zeros(len(rewards)), 0.0
    for t in range(len(rewards)):
        g = rewards[t] + gamma * g
        G[t] = g
    return G


def not_reversed(rewards, gamma):
    """Appends while walking backwards and returns the list's order."""
    out, g = [], 0.0
    for r in reversed(rewards):
        g = r + gamma * g
        out.append(g)
    return np.array(out)


def no_discount(rewards, gamma):
    return np.cumsum(np.asarray(rewards, dtype=float)[::-1])[::-1].copy()


def gamma_on_reward(rewards, gamma):
    G, g = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        g = gamma * rewards[t] + g
        G[t] = g
    return G


def discount_from_start(rewards, gamma):
    r = np.asarray(rewards, dtype=float)
    return np.cumsum((gamma ** np.arange(len(r)) * r)[::-1])[::-1].copy()


def only_g0(rewards, gamma):
    return float(sum(gamma**k * r for k, r in enumerate(rewards)))


def zeros_like_int(rewards, gamma):
    G, g = np.zeros_like(rewards), 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        G[t] = g
    return G


def hard_coded_gamma(rewards, gamma):
    return backward_loop(rewards, 0.98)


def in_place(rewards, gamma):
    if isinstance(rewards, np.ndarray):
        for t in reversed(range(len(rewards) - 1)):
            rewards[t] += gamma * rewards[t + 1]
        return rewards.astype(float)
    return backward_loop(rewards, gamma)


def as_tensor(rewards, gamma):
    return torch.as_tensor(backward_loop(rewards, gamma))


def column(rewards, gamma):
    return backward_loop(rewards, gamma)[:, None]


def stored_before_update(rewards, gamma):
    """Stores G[t] before adding r_t: each G[t] holds G_{t+1}."""
    G, g = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        G[t] = g
        g = rewards[t] + gamma * g
    return G


def as_string(rewards, gamma):
    return str(backward_loop(rewards, gamma))


def string_array(rewards, gamma):
    return backward_loop(rewards, gamma).astype(str)


def reversed_view(rewards, gamma):
    """The right numbers, built backwards and returned as a view with negative strides (torch.as_tensor refuses it)."""
    out, g = [], 0.0
    for r in reversed(rewards):
        g = r + gamma * g
        out.append(g)
    return np.array(out)[::-1]


@pytest.mark.parametrize("fn", [reference_discounted_returns, discounted_returns, backward_loop, vectorised])
def test_right_returns_pass(fn):
    v = verdict_returns(fn)
    assert v.passed, v.message


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (off_by_one, "discounted once too often"),
        (forward_sum, "sums the rewards up to step t"),
        (not_reversed, "reverse order"),
        (no_discount, "not discounted"),
        (gamma_on_reward, "multiplies the reward instead of the future return"),
        (discount_from_start, "counted from the start of the episode"),
        (only_g0, "only the return of the whole episode"),
        (zeros_like_int, "rounds its results to whole numbers"),
        (hard_coded_gamma, "ignores the discount it is given"),
        (in_place, "changes the rewards it was given"),
        (list_answer, "gives back a Python list"),
        (as_tensor, "gives back a torch tensor"),
        (column, "shape (3, 1)"),
        (stored_before_update, "stored before r_t is added"),
        (as_string, "gives back text"),
        (string_array, "something other than numbers"),
        (lambda r, g: "1.5", "gives back text"),
        (reversed_view, "reversed view"),
        (lambda r, g: None, "gives back nothing"),
    ],
    ids=lambda x: getattr(x, "__name__", str(x))[:30],
)
def test_wrong_returns_get_the_right_hint(wrong, expected):
    v = verdict_returns(wrong)
    assert not v.passed, "the check accepted a wrong answer"
    assert expected in v.message, v.message
    assert in_three_steps(v.levels) is None, in_three_steps(v.levels)


def test_the_first_step_rule_flags_code_and_passes_words():
    """The rule of in_three_steps can fail: the hints that hand over code, as they were, break it."""
    for code in ("lp[np.arange(len(actions)), actions]", "b* weights each reward by its squared score, "
                 "sum(s**2 * r) / sum(s**2)", "use `torch.log`", "G_t = r_t + gamma G_{t+1}", "torch.as_tensor(G)"):
        assert not code_free(code), code
    assert code_free("the discount multiplies the reward instead of the future return")
    assert in_three_steps(("one line only",)) is not None
    assert in_three_steps(("G[t] is stored first", "where", "fix")) is not None
    assert in_three_steps(("words only", "where: G[t]", "fix: G[t] = g")) is None


def test_not_done_yet():
    def stub(rewards, gamma):
        raise NotImplementedError()

    assert "not attempted yet" in verdict_returns(stub).message


# ------------------------------------------------------------ normalised returns
def solved_normalise_returns():
    """The solved notebook's own exercise cell, run on its own."""
    nb = nbformat.read(REPO_ROOT / "notebooks" / "solutions" / "02_reinforce.ipynb", as_version=4)
    source = next(c.source for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "normalise_returns")
    namespace = {"np": np}
    exec(source, namespace)  # noqa: S102
    return namespace["normalise_returns"]


def normalise_by_hand(returns):
    """A student's right answer, step by step."""
    T = len(returns)
    mean = sum(returns) / T
    std = np.sqrt(sum((g - mean) ** 2 for g in returns) / T)
    return np.array([(g - mean) / (std + 1e-8) for g in returns])


def normalise_float32(returns):
    G = np.asarray(returns, dtype=np.float32)
    return (G - G.mean()) / (G.std() + np.float32(1e-8))


def normalise_guarded(returns):
    """Right too: a constant return gives zeros either way."""
    std = returns.std()
    return np.zeros_like(returns) if std == 0 else (returns - returns.mean()) / (std + 1e-8)


def normalise_in_place(returns):
    returns -= returns.mean()
    returns /= returns.std() + 1e-8
    return returns


def _norm(centre=True, scale="std", ddof=0, eps=1e-8, sign=1.0):
    def fn(returns):
        G = np.asarray(returns, dtype=np.float64)
        c = G - G.mean() if centre else G
        if scale == "std":
            return sign * c / (G.std(ddof=ddof) + eps)
        if scale == "var":
            return sign * c / (G.var(ddof=ddof) + eps)
        if scale == "sqrt":
            return sign * c / np.sqrt(G.var() + eps)
        return sign * c

    fn.__name__ = f"norm_centre={centre}_scale={scale}_ddof={ddof}_eps={eps}_sign={sign}"
    return fn


def test_the_solved_cell_is_the_reference_bit_for_bit():
    """The solved notebook's answer is helpers.returns.normalise (what train uses), bit for bit, on every case."""
    solved = solved_normalise_returns()
    for G, _ in NORMALISE_RETURNS_INPUTS:
        np.testing.assert_array_equal(solved(G), normalise(G))
    assert reference_normalise_returns is normalise


@pytest.mark.parametrize(
    "fn",
    [reference_normalise_returns, solved_normalise_returns(), normalise_by_hand, normalise_float32,
     normalise_guarded, _norm()],
    ids=lambda f: getattr(f, "__name__", str(f))[:30],
)
def test_right_normalised_returns_pass(fn):
    v = verdict_normalise(fn)
    assert v.passed, v.message


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (_norm(ddof=1), "over T - 1 steps"),
        (_norm(centre=False), "scaled but not centred: normalising"),
        (_norm(centre=False, ddof=1), "and the spread is taken over T - 1 steps"),
        (_norm(scale="none"), "centred but not scaled"),
        (_norm(scale="var"), "divided by their variance"),
        (_norm(sign=-1.0), "wrong sign"),
        (_norm(scale="sqrt"), "inside the square root"),
        (_norm(eps=0.0), "guard against a zero spread is missing"),
        (lambda G: (G - G.mean()) / G.std() if G.std() == 0 else normalise(G),
         "every return of the episode is the same"),
        (lambda G: (G - G.min()) / (G.max() - G.min()), "min-max scaling"),
        (normalise_in_place, "changes the returns it was given"),
        (lambda G: list(normalise(G)), "gives back a Python list"),
        (lambda G: torch.as_tensor(normalise(G)), "gives back a torch tensor"),
        (lambda G: normalise(G)[:, None], "shape (4, 1)"),
        (lambda G: float(normalise(G)[0]), "gives back one number"),
        (lambda G: None, "gives back nothing"),
        (lambda G: normalise(G) + 0.1,
         "none of the usual slips explains them; w for G = [1, 2, 3, 4] is wrong: at index"),
    ],
    ids=lambda x: getattr(x, "__name__", str(x))[:30],
)
def test_wrong_normalised_returns_get_the_right_hint(wrong, expected):
    with np.errstate(all="ignore"):  # as exercise() runs the cases: 0 / 0 is the slip here, not the test's fault
        v = verdict_normalise(wrong)
    assert not v.passed, "the check accepted a wrong answer"
    assert expected in v.message, v.message
    assert in_three_steps(v.levels) is None, in_three_steps(v.levels)


def test_normalise_not_done_yet():
    def stub(returns):
        raise NotImplementedError()

    assert "not attempted yet" in verdict_normalise(stub).message


# ------------------------------------------------------------------- the loss
def student_loss(log_probs, returns, baseline, b=20.0, values=None, *, sign=1.0, reduce="mean", norm="full",
                 detach=True, unbiased=False, hard_b=None, add=False, in_place=False, eps=1e-8):
    """A student's loss with switches for the usual slips."""
    b = hard_b if hard_b is not None else b
    if baseline == "none":
        w = returns
    elif baseline == "constant":
        if in_place:
            returns -= b
            w = returns
        else:
            w = returns + b if add else returns - b
    elif baseline == "normalised":
        if norm == "full":
            w = (returns - returns.mean()) / (returns.std(unbiased=unbiased) + eps)
        elif norm == "std only":
            w = returns / returns.std()
        elif norm == "mean only":
            w = returns - returns.mean()
        else:
            w = returns
    elif baseline == "value":
        v = values.detach() if detach else values
        w = returns - v
    else:
        raise ValueError(baseline)
    terms = -sign * log_probs * w
    return terms.mean() if reduce == "mean" else terms.sum() if reduce == "sum" else terms


def float32_loss(log_probs, returns, baseline, b=20.0, values=None):
    """Right, with the weights cast to float32 before the product."""
    return student_loss(log_probs, returns.float(), baseline, b, values)


def dict_dispatch(log_probs, returns, baseline, b=20.0, values=None):
    """Right, written another way (a dict of weight functions, a KeyError for unknown names)."""
    weights = {
        "none": lambda: returns,
        "constant": lambda: returns - b,
        "normalised": lambda: (returns - returns.mean()) / (returns.std(correction=0) + 1e-8),
        "value": lambda: returns - values.detach(),
    }[baseline]()
    return -torch.mean(log_probs * weights)


def via_reference_weights(log_probs, returns, baseline, b=20.0, values=None):
    v = None if values is None else values.detach().numpy()
    w = torch.as_tensor(episode_weights(returns.numpy(), baseline, b, v), dtype=log_probs.dtype)
    return -(log_probs * w).mean()


def _with(**kw):
    def fn(log_probs, returns, baseline, b=20.0, values=None):
        return student_loss(log_probs, returns, baseline, b, values, **kw)

    fn.__name__ = "_".join(f"{k}={v}" for k, v in kw.items())
    return fn


@pytest.mark.parametrize(
    "fn",
    [reference_reinforce_loss, _with(), float32_loss, dict_dispatch, via_reference_weights],
    ids=lambda f: f.__name__,
)
def test_right_losses_pass(fn):
    v = verdict_loss(fn)
    assert v.passed, v.message


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (_with(sign=-1.0), "the loss has the wrong sign"),
        (_with(reduce="sum"), "sums over the episode's steps"),
        (_with(reduce="none"), "reduce it to one number"),
        (_with(norm="none"), "were not normalised"),
        (_with(unbiased=True), "over T - 1 steps"),
        (_with(eps=0.0), "divide by std G + 1e-8"),
        (_with(norm="std only"), "scaled but not centred"),
        (_with(norm="mean only"), "centred but not divided by their spread"),
        (_with(detach=False), "gradient into the critic's values"),
        (_with(hard_b=20.0), "written into the function, not taken from its argument"),
        (_with(add=True), "added to the returns instead of subtracted"),
        (_with(in_place=True), "changes the returns it was given"),
        (lambda lp, G, baseline, b=20.0, values=None: _with()(lp, G, baseline, b, values).item(),
         "gives back a plain number, so no gradient"),
        (lambda lp, G, baseline, b=20.0, values=None: _with()(lp.detach(), G, baseline, b, values),
         "no gradient flows back"),
        (lambda lp, G, baseline, b=20.0, values=None: _with()(lp, G, "constant" if baseline == "none" else baseline,
                                                              b, values), "something was subtracted"),
        (lambda lp, G, baseline, b=20.0, values=None: _with()(lp, G, "constant" if baseline == "value" else baseline,
                                                              b, values), "the constant b was subtracted"),
        (lambda lp, G, baseline, b=20.0, values=None: _with()(lp, G, "value" if baseline == "normalized" else
                                                              baseline, b, values) if baseline != "normalized"
         else -(lp * G).mean(), "raise a ValueError"),
    ],
    ids=lambda x: getattr(x, "__name__", str(x))[:30],
)
def test_wrong_losses_get_the_right_hint(wrong, expected):
    v = verdict_loss(wrong)
    assert not v.passed, "the check accepted a wrong answer"
    assert expected in v.message, v.message
    assert in_three_steps(v.levels) is None, in_three_steps(v.levels)


def test_reference_loss_is_the_trainers_formula():
    """reinforce_loss equals train()'s -(log_prob * w).mean() with w from episode_weights, for every variant."""
    torch.manual_seed(0)
    lp = torch.randn(30, requires_grad=True)
    G = discounted_returns(np.ones(30), 0.98)
    v = torch.randn(30) + 20
    for baseline in ("none", "constant", "normalised", "value", "centred", "scaled", "constant_scaled"):
        values = v.numpy().astype(np.float64) if baseline == "value" else None
        w = torch.as_tensor(episode_weights(G, baseline, 20.0, values), dtype=torch.float32)
        torch.testing.assert_close(reference_reinforce_loss(lp, G, baseline, 20.0, v), -(lp * w).mean())


def test_reference_loss_bad_input():
    with pytest.raises(ValueError, match="shape"):
        reference_reinforce_loss(torch.zeros(3), np.zeros(4), "none")
    with pytest.raises(ValueError, match="unknown baseline"):
        reference_reinforce_loss(torch.zeros(3), np.zeros(3), "normalized")
    with pytest.raises(ValueError, match="values"):
        reference_reinforce_loss(torch.zeros(3), np.zeros(3), "value")
