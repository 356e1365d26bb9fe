"""Every student notebook, opened and run in JupyterLab as a student does.

nbmake proves the cells run; these tests prove the student sees them work:
no traceback, every widget rendered, the episode player with its frames and
controls, every figure drawn. Then, in the same kernel, a student's round
trip through some of its exercises: a wrong answer gets its hint, the right
one gets ``[ok]``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest
from labdriver import rendered, require_browser

require_browser()

REPO = Path(__file__).resolve().parents[2]
STUDENT_NOTEBOOKS = sorted(p.name for p in (REPO / "notebooks").glob("*.ipynb"))

# What a notebook must show at least (its widgets, episode players and images), beyond "nothing broken".
MUST_SHOW = {
    "00_cartpole_environment.ipynb": {"widgets": 1, "animations": 1, "images": 1},
}


def _problem_report(name: str, problems: list, shot: Path) -> str:
    lines = [f"{name} in JupyterLab shows {len(problems)} problem(s):"] + [f"  {p}" for p in problems]
    return "\n".join(lines + [f"screenshot: {shot}"])


# ----------------------------------------------------------------- round trip
@dataclass(frozen=True)
class RoundTrip:
    """An exercise, a plausible wrong answer to it, and the hint that answer must get."""

    notebook: str  # relative to the server root
    name: str  # the function the exercise asks for, and the name its check prints
    wrong: str  # a whole exercise cell with a typical mistake
    hint: str  # a regular expression the hint for ``wrong`` must match
    right: str | None = None  # the right cell; None: the solved notebook's cell

    @property
    def id(self) -> str:
        return f"{Path(self.notebook).stem}-{self.name}"


# Typical mistakes, written as a student would (self-contained, so they do not depend on the notebook's names).
UNCLIPPED_EULER_STEP = """import numpy as np


def euler_step(state, force):
    # applies the requested force as it is: forgets the course's +-1 N clip
    x, x_dot, theta, theta_dot = state
    g, m_cart, m_pole, half_length, tau = 9.8, 1.0, 0.1, 0.5, 0.02
    total = m_cart + m_pole
    sin, cos = np.sin(theta), np.cos(theta)
    temp = (force + m_pole * half_length * theta_dot**2 * sin) / total
    theta_acc = (g * sin - cos * temp) / (half_length * (4 / 3 - m_pole * cos**2 / total))
    x_acc = temp - m_pole * half_length * theta_acc * cos / total
    return np.array([x + tau * x_dot, x_dot + tau * x_acc, theta + tau * theta_dot, theta_dot + tau * theta_acc])
"""

UNDISCOUNTED_RETURNS = """import numpy as np


def discounted_returns(rewards, gamma):
    # adds up the rewards to go, but forgets to discount them
    return np.cumsum(np.asarray(rewards, dtype=np.float64)[::-1])[::-1].copy()
"""

UNSYNCED_REINFORCE = """def reinforce(config, seed, episodes):
    # the whole loop, but the policy's numpy copy is never refreshed after the step (no policy.sync())
    import numpy as np
    import torch

    from helpers.policies import ValueBaseline
    from helpers.registry import make_policy
    from helpers.reinforce import reinforce_loss
    from helpers.returns import discounted_returns
    from helpers.wrappers import make_env

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    value = value_opt = None
    if config.baseline == "value":
        value = ValueBaseline(4)
        value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr)
    episode_returns = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        states, zs, rewards, done = [], [], [], False
        while not done:
            z, action = policy.sample(obs, rng)
            states.append(obs)
            zs.append(z)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(reward)
            done = terminated or truncated
        G = discounted_returns(rewards, config.gamma)
        s = torch.as_tensor(np.asarray(states), dtype=torch.float32)
        values = None
        if value is not None:
            values = value(s)
            value_loss = ((torch.as_tensor(G, dtype=torch.float32) - values) ** 2).mean()
            value_opt.zero_grad()
            value_loss.backward()
            value_opt.step()
        log_probs = policy.log_prob(s, torch.as_tensor(np.asarray(zs), dtype=torch.float32))
        loss = reinforce_loss(log_probs, torch.as_tensor(G), config.baseline, config.baseline_value, values)
        opt.zero_grad()
        loss.backward()
        opt.step()
        episode_returns.append(float(sum(rewards)))
    return episode_returns
"""

ROUND_TRIPS = [
    RoundTrip("notebooks/00_cartpole_environment.ipynb", "euler_step", UNCLIPPED_EULER_STEP,
              hint=r"^the force acts as requested, even beyond the course.s bound"),
    RoundTrip("notebooks/02_reinforce.ipynb", "discounted_returns", UNDISCOUNTED_RETURNS, hint=r"^no discount"),
    RoundTrip("notebooks/02_reinforce.ipynb", "reinforce", UNSYNCED_REINFORCE,
              hint=r"^the policy kept acting with its initial weights"),
]  # fmt: skip


def _solved_cell(trip: RoundTrip, root: Path) -> str:
    """The solved notebook's version of the exercise cell (solution markers are comments)."""
    solved = root / Path(trip.notebook).parent / "solutions" / Path(trip.notebook).name
    if not solved.exists():
        pytest.skip(f"no solved notebook {solved.name} to take the right answer from")
    for cell in nbformat.read(solved, as_version=4).cells:
        if cell.cell_type == "code" and f"def {trip.name}(" in cell.source and "### BEGIN SOLUTION" in cell.source:
            return cell.source
    pytest.fail(f"{solved.name}: no solved cell defines {trip.name}")


def _verdict(output: str, name: str) -> str:
    """The check's line for ``name`` in a cell's output ('[ok] ...' or '[not yet] ...')."""
    for line in output.splitlines():
        if re.match(rf"^\[(ok|not yet)\] {re.escape(name)}:", line):
            return line
    raise AssertionError(f"the check printed no verdict for {name}; its output was:\n{output}")


def _round_trip(nb, trip: RoundTrip, lab_root: Path) -> None:
    """A wrong answer, then the right one, typed into the exercise of a notebook that has been run."""
    right = trip.right or _solved_cell(trip, lab_root)
    exercise = nb.find_cell(rf"def {trip.name}\(", "NotImplementedError")
    check = nb.find_cell(rf"exercise\(\s*[\"']{trip.name}[\"']")

    # Not done yet: the check said so in one line when the notebook ran, and the notebook went on with the reference.
    output = "\n".join(o["text"] for o in nb.inspect()[check]["outputs"])
    first = _verdict(output, trip.name)
    assert first.startswith(f"[not yet] {trip.name}: not attempted yet"), first
    assert "uses the reference" in output, output

    # A typical mistake gets its specific hint.
    nb.type_into(exercise, trip.wrong)
    assert nb.run_cell(exercise).strip() == "", "the wrong answer's cell itself should run silently"
    wrong = _verdict(nb.run_cell(check), trip.name)
    assert wrong.startswith(f"[not yet] {trip.name}: "), wrong
    hint = wrong.removeprefix(f"[not yet] {trip.name}: ")
    assert not hint.startswith(("not attempted yet", "your function raised")), f"a generic message, not a hint: {wrong}"
    assert re.search(trip.hint, hint), f"{trip.id}: the hint {hint!r} does not match {trip.hint!r}"

    # The right answer passes.
    nb.type_into(exercise, right)
    nb.run_cell(exercise)
    ok = _verdict(nb.run_cell(check), trip.name)
    assert ok.startswith(f"[ok] {trip.name}: "), f"{trip.id}: {ok}"
    assert not [p for p in nb.problems() if p.cell in (exercise, check)], trip.id


def test_every_round_trip_is_in_a_student_notebook():
    assert {Path(t.notebook).name for t in ROUND_TRIPS} <= set(STUDENT_NOTEBOOKS)


@pytest.mark.parametrize(
    "name",
    STUDENT_NOTEBOOKS or [pytest.param("", marks=pytest.mark.skip(reason="no student notebooks in notebooks/ yet"))],
    ids=lambda name: Path(name).stem,
)
def test_student_notebook_runs_and_renders(name: str, open_notebook, lab_root: Path, screenshot_path: Path):
    """Run All, as a student does first; then, in the same kernel, the round trips through its exercises."""
    nb = open_notebook(f"notebooks/{name}")
    nb.run_all()
    shot = nb.screenshot(screenshot_path)
    problems = nb.problems()
    assert not problems, _problem_report(name, problems, shot)
    counts = rendered(nb.inspect())
    short = {k: f"{counts[k]} < {v}" for k, v in MUST_SHOW.get(name, {}).items() if counts[k] < v}
    assert not short, f"{name} should show more: {short} (screenshot: {shot})"
    for trip in (t for t in ROUND_TRIPS if Path(t.notebook).name == name):
        try:
            _round_trip(nb, trip, lab_root)
        except Exception as exc:  # the page as the round trip failed, beside the notebook's screenshot
            raise AssertionError(f"{exc}\nscreenshot: {nb.screenshot(shot.with_name(f'{trip.id}.png'))}") from exc
