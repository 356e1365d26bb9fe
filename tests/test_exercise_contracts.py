"""Every answer an exercise check accepts runs through the notebook cells that use it.

A check that accepts an answer the later cells cannot use (a numpy array where a
cell calls ``torch.stack``, an array of one element where a cell formats a number)
hands the student a notebook that breaks further down. Here each exercise of
notebooks 00 to 05 gets a few answers of different types, precisions and
shapes, written as a student would write the exercise cell.
For each answer the solved notebook's own cells run in one namespace, in order,
with the exercise cell's source replaced by the answer:

* the cells run are the check cell, every later cell that uses a name whose
  value came from the exercise (followed from cell to cell: 00's summary prints
  the ``gap`` of the replay that called ``euler_step``), and the earlier cells
  those need (found from the names each cell reads and binds, with
  ``symtable``); the studies and long training cells, which use none of the
  exercise functions, are left out, so the whole file runs in a few seconds
  (notebook 02's loop, ``reinforce``, is used by two training cells, which do
  run: in fast mode they train 240 short episodes each, under a second);
* the check runs under ``PG_STRICT=1``: an answer it rejects raises
  ``ExerciseFailed`` in the check cell (these answers are listed as rejected,
  with the words of the hint), and an answer it accepts must then run every
  later cell without error.

``test_a_check_that_lets_a_wrong_type_through_fails_here`` shows that the test can
fail: with a check weakened to compare values only (what the checks did before),
the wrong-type answers pass the check and break a later cell of the notebook.
"""

from __future__ import annotations

import ast
import contextlib
import io
import re
import symtable
import warnings
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import matplotlib
import nbformat
import numpy as np
import pytest

from helpers.checks import EXERCISES, ExerciseFailed, as_array, compare

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SOLUTIONS = Path(__file__).resolve().parent.parent / "notebooks" / "solutions"
NOTEBOOK_OF = {
    "euler_step": "00_cartpole_environment",
    "discounted_returns": "02_reinforce",
    "normalise_returns": "02_reinforce",
    "reinforce_loss": "02_reinforce",
    "reinforce": "02_reinforce",
    "gaussian_log_prob": "01_policy_gradient_theory",
    "gaussian_score_mu": "01_policy_gradient_theory",
    "optimal_baseline": "01_policy_gradient_theory",
    "squashed_log_prob": "03_bounded_actions",
    "penalised_reward": "03_bounded_actions",
    "log_softmax": "04_discrete_actions",
    "categorical_log_prob": "04_discrete_actions",
    "softmax_entropy": "04_discrete_actions",
    "td_advantage": "05_actor_critic",
    "StopAtMeanReturn": "05_actor_critic",
}


# ------------------------------------------------------------ reading the notebook
@dataclass(frozen=True)
class Cell:
    index: int
    source: str
    binds: frozenset[str]
    reads: frozenset[str]
    grade_id: str | None


def names(source: str) -> tuple[frozenset[str], frozenset[str]]:
    """The module-level names a cell binds, and those it reads before binding them itself.

    Reads are followed in execution order (the value of an assignment before its targets, a loop's
    iterable before its variable); names local to a comprehension, a lambda or a function do not
    count, and the module-level names a function or class body reads count where it is defined.
    """
    reader = _Reader(_body_reads(source))
    reader.scan(ast.parse(source).body, set())
    return frozenset(reader.binds), frozenset(reader.reads)


def _body_reads(source: str) -> dict[str, set[str]]:
    """Function or class name -> the module-level names its body (and what it nests) reads."""
    scopes: dict[str, set[str]] = {}
    for table in symtable.symtable(source, "<cell>", "exec").get_children():
        found, stack = set(), [table]
        while stack:
            t = stack.pop()
            found |= {s.get_name() for s in t.get_symbols() if s.is_global() and s.is_referenced()}
            stack.extend(t.get_children())
        scopes.setdefault(table.get_name(), set()).update(found)
    return scopes


class _Reader:
    """Walks a cell's statements in execution order; ``bound`` is what the cell has bound so far."""

    def __init__(self, scopes: dict[str, set[str]]) -> None:
        self.scopes = scopes
        self.binds: set[str] = set()
        self.reads: set[str] = set()

    def read(self, node: ast.AST | None, bound: set[str]) -> None:
        if node is not None:
            self.reads.update(_loads(node) - bound)

    def bind(self, target: ast.AST, bound: set[str]) -> None:
        new = {n.id for n in ast.walk(target) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        bound |= new
        self.binds.update(new)

    def bind_name(self, name: str, bound: set[str]) -> None:
        bound.add(name)
        self.binds.add(name)

    def scan(self, stmts: list[ast.stmt], bound: set[str]) -> None:
        for st in stmts:
            getattr(self, f"_{type(st).__name__.removeprefix('Async')}", self.read)(st, bound)

    def _Assign(self, st: ast.Assign | ast.AnnAssign | ast.AugAssign, bound: set[str]) -> None:
        self.read(st.value, bound)
        for t in st.targets if isinstance(st, ast.Assign) else [st.target]:
            self.read(t, bound)  # subscripts and attributes read their object; AugAssign reads the name
            if isinstance(st, ast.AugAssign) and isinstance(t, ast.Name):
                self.reads.update({t.id} - bound)
            self.bind(t, bound)

    _AnnAssign = _AugAssign = _Assign

    def _For(self, st: ast.For | ast.AsyncFor, bound: set[str]) -> None:
        self.read(st.iter, bound)
        self.bind(st.target, bound)
        self.scan(st.body, bound)
        self.scan(st.orelse, bound)

    def _While(self, st: ast.While | ast.If, bound: set[str]) -> None:
        self.read(st.test, bound)
        self.scan(st.body, bound)
        self.scan(st.orelse, bound)

    _If = _While

    def _With(self, st: ast.With | ast.AsyncWith, bound: set[str]) -> None:
        for item in st.items:
            self.read(item.context_expr, bound)
            if item.optional_vars is not None:
                self.bind(item.optional_vars, bound)
        self.scan(st.body, bound)

    def _Try(self, st: ast.Try, bound: set[str]) -> None:
        self.scan(st.body, bound)
        for h in st.handlers:
            self.read(h.type, bound)
            if h.name:
                bound.add(h.name)
            self.scan(h.body, bound)
        self.scan(st.orelse, bound)
        self.scan(st.finalbody, bound)

    def _FunctionDef(self, st: ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef, bound: set[str]) -> None:
        for d in [*st.decorator_list, *getattr(st, "bases", [])]:
            self.read(d, bound)
        self.reads.update(self.scopes.get(st.name, set()) - bound)
        self.bind_name(st.name, bound)

    _ClassDef = _FunctionDef

    def _Import(self, st: ast.Import | ast.ImportFrom, bound: set[str]) -> None:
        for alias in st.names:
            self.bind_name((alias.asname or alias.name).split(".")[0], bound)

    _ImportFrom = _Import


def _loads(node: ast.AST) -> set[str]:
    """Names an expression (or a simple statement) reads, leaving out those local to its comprehensions and lambdas."""
    if isinstance(node, ast.ListComp | ast.SetComp | ast.GeneratorExp | ast.DictComp):
        local = {n.id for g in node.generators for n in ast.walk(g.target) if isinstance(n, ast.Name)}
        parts = [node.key, node.value] if isinstance(node, ast.DictComp) else [node.elt]
        parts += [x for g in node.generators for x in (g.iter, *g.ifs)]
        return set().union(*(_loads(x) for x in parts)) - local
    if isinstance(node, ast.Lambda):
        local = {a.arg for a in ast.walk(node.args) if isinstance(a, ast.arg)}
        return _loads(node.body) - local
    if isinstance(node, ast.Name):
        return {node.id} if isinstance(node.ctx, ast.Load) else set()
    return set().union(set(), *(_loads(child) for child in ast.iter_child_nodes(node)))


@cache
def cells(notebook: str) -> tuple[Cell, ...]:
    nb = nbformat.read(SOLUTIONS / f"{notebook}.ipynb", as_version=4)
    out = []
    for i, c in enumerate(nb.cells):
        if c.cell_type == "code":
            binds, reads = names(c.source)
            out.append(Cell(i, c.source, binds, reads, c.metadata.get("nbgrader", {}).get("grade_id")))
    return tuple(out)


def last_binding(code: tuple[Cell, ...], name: str, before: int) -> int | None:
    """The position (in ``code``) of the last cell before position ``before`` that binds ``name``."""
    return next((k for k in range(before - 1, -1, -1) if name in code[k].binds), None)


@dataclass(frozen=True)
class Plan:
    code: tuple[Cell, ...]  # the notebook's code cells, the exercise cell holding the answer
    exercise: int  # positions in code
    check: int
    users: tuple[int, ...]  # later cells that use what the exercise produced
    run: tuple[int, ...]  # every cell to run, in order


@cache
def plan(name: str, answer: str | None = None) -> Plan:
    """Which cells run for exercise ``name`` when its cell holds ``answer`` (None: the solved cell)."""
    code = cells(NOTEBOOK_OF[name])
    exercise = next(k for k, c in enumerate(code) if c.grade_id == name)
    if answer is not None:
        old = code[exercise]
        code = (*code[:exercise], Cell(old.index, answer, *names(answer), old.grade_id), *code[exercise + 1:])
    pattern = re.compile(rf"^{name}\s*=\s*exercise\(\s*[\"']{name}[\"']\s*,\s*{name}\s*\)\s*$")
    check = next(k for k, c in enumerate(code) if pattern.match(c.source.strip()))
    assert check > exercise, f"{name}: the check cell must follow the exercise cell"
    tainted = {check}
    for k in range(check + 1, len(code)):
        if any(last_binding(code, n, k) in tainted for n in code[k].reads):
            tainted.add(k)
    need, todo = set(tainted) | {exercise}, list(tainted | {exercise})
    while todo:
        k = todo.pop()
        for n in code[k].reads:
            j = last_binding(code, n, k)
            if j is not None and j not in need:
                need.add(j)
                todo.append(j)
    return Plan(code, exercise, check, tuple(sorted(tainted - {check})), tuple(sorted(need)))


class LaterCellFailed(AssertionError):
    """An answer the check accepted broke a later cell of the notebook."""


def run_with(name: str, answer: str | None) -> dict:
    """Run the notebook's cells of ``plan(name)`` with the exercise cell replaced by ``answer``.

    ``None`` runs the solved notebook's own exercise cell. Raises ``ExerciseFailed`` if the check
    rejects the answer, ``LaterCellFailed`` (naming the cell and its error) if a later cell fails.
    """
    notebook = NOTEBOOK_OF[name]
    p = plan(name, answer)
    code = p.code
    namespace: dict = {"__name__": "__main__"}
    out = io.StringIO()
    try:
        for k in p.run:
            source = code[k].source
            try:
                with contextlib.redirect_stdout(out), np.errstate(all="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore", DeprecationWarning)  # numpy on 0-d tensors, fed back by a cell
                    exec(compile(source, f"<{notebook} cell {code[k].index}>", "exec"), namespace)  # noqa: S102
            except ExerciseFailed:
                raise
            except Exception as exc:
                if k <= p.check:
                    raise
                raise LaterCellFailed(
                    f"{notebook} cell {code[k].index} failed with the accepted answer: {type(exc).__name__}: {exc}"
                ) from exc
    finally:
        plt.close("all")
    return namespace


@pytest.fixture(autouse=True)
def notebook_setting(monkeypatch, tmp_path):
    """As the notebooks run under test: strict checks, fast mode, the notebook's folder, a cache of our own."""
    monkeypatch.setenv("PG_STRICT", "1")
    monkeypatch.setenv("PG_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.chdir(SOLUTIONS)


# ------------------------------------------------------------ the answers
def replace_body(name: str, body: str) -> str:
    """The solved exercise cell with the lines between BEGIN and END SOLUTION replaced by ``body``."""
    source = cells(NOTEBOOK_OF[name])[plan(name).exercise].source
    before, rest = source.split("### BEGIN SOLUTION\n", 1)
    indent = re.search(r"( *)$", before).group(1)
    after = rest.split("### END SOLUTION", 1)[1].removeprefix("\n")
    lines = "".join((indent + line if line.strip() else "") + "\n" for line in body.strip("\n").split("\n"))
    return before[: len(before) - len(indent)] + lines + after


EULER = """\
x, x_dot, theta, theta_dot = state
f = min(max(float(force), -1.0), 1.0)
sin, cos = np.sin(theta), np.cos(theta)
temp = (f + M_POLE * L * theta_dot**2 * sin) / (M_CART + M_POLE)
theta_acc = (G * sin - cos * temp) / (L * (4 / 3 - M_POLE * cos**2 / (M_CART + M_POLE)))
x_acc = temp - M_POLE * L * theta_acc * cos / (M_CART + M_POLE)
nxt = [x + TAU * x_dot, x_dot + TAU * x_acc, theta + TAU * theta_dot, theta_dot + TAU * theta_acc]
"""
LOG_PROB = "-0.5 * ((a - mu) / sigma) ** 2 - torch.log(sigma) - 0.5 * math.log(2 * math.pi)"
SQUASH = "log_prob_u - math.log(bound) - 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))"
TD = """\
r, v, vn = (np.asarray(x, dtype=np.float64) for x in (rewards, values, next_values))
delta = r + gamma * vn * (1.0 - np.asarray(terminated, dtype=np.float64)) - v
"""
RETURNS = """\
out, g = [], 0.0
for r in reversed(rewards):
    g = r + gamma * g
    out.append(g)
"""
WEIGHTS = """\
if baseline == "none":
    w = returns
elif baseline == "constant":
    w = returns - b
elif baseline == "normalised":
    w = (returns - returns.mean()) / (returns.std(correction=0) + 1e-8)
elif baseline == "value":
    w = returns - values.detach()
else:
    raise ValueError(f"unknown baseline {baseline!r}")
"""
LOOP = """\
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
    states_t = torch.tensor(np.array(states), dtype=torch.float32)
    zs_t = torch.tensor(np.array(zs), dtype=torch.float32)
    values = None
    if value is not None:
        values = value(states_t)
        value_loss = torch.nn.functional.mse_loss(values, torch.as_tensor(G, dtype=torch.float32))
        value_opt.zero_grad()
        value_loss.backward()
        value_opt.step()
    loss = reinforce_loss(policy.log_prob(states_t, zs_t), torch.as_tensor(G), config.baseline,
                          config.baseline_value, values)
    opt.zero_grad()
    loss.backward()
    opt.step()
    policy.sync()
    APPEND
"""


def loop(append: str = "episode_returns.append(float(sum(rewards)))", end: str = "") -> str:
    """The REINFORCE loop as a student might write it, with its own line that records each episode's return."""
    return LOOP.replace("APPEND", append) + end


CALLBACK = """\
for info in self.locals["infos"]:
    if "episode" in info:
        self.steps.append(self.num_timesteps)
        self.returns.append(float(info["episode"]["r"]))
"""
STOP = "return not (len(self.returns) >= self.window and np.mean(self.returns[-self.window:]) >= self.threshold)"

# name -> id -> (body of the exercise cell, or None for the solved cell's own; None if accepted, else hint words)
ANSWERS: dict[str, dict[str, tuple[str | None, str | None]]] = {
    "euler_step": {
        "solution": (None, None),
        "float32 array": (EULER + "return np.array(nxt, dtype=np.float32)", None),
        "list": (EULER + "return [float(v) for v in nxt]", None),
        "tuple": (EULER + "return tuple(nxt)", None),
        "a torch tensor": (EULER + "return torch.tensor(nxt, dtype=torch.float64)", None),
        "state + tau * derivative": (
            EULER.split("nxt = ")[0] + "deriv = np.array([x_dot, x_acc, theta_dot, theta_acc])\n"
            "return np.asarray(state, dtype=float) + TAU * deriv", None),
        "copies the state it was given": (EULER + "s = state.copy()\nreturn tuple(nxt) if s is not None else s",
                                          "replay"),
    },
    "discounted_returns": {
        "solution": (None, None),
        "a reversed list, as an array": (RETURNS + "return np.array(out[::-1])", None),
        "float32": ("G = np.zeros(len(rewards), dtype=np.float32)\ng = 0.0\n"
                    "for t in reversed(range(len(rewards))):\n    g = rewards[t] + gamma * g\n    G[t] = g\n"
                    "return G", None),
        "a matrix of discounts": ("r = np.asarray(rewards, dtype=np.float64)\nt = np.arange(len(r))\n"
                                  "k_minus_t = t[None, :] - t[:, None]\n"
                                  "return np.where(k_minus_t >= 0, gamma ** np.maximum(k_minus_t, 0), 0.0) @ r",
                                  None),
        "a list": (RETURNS + "return out[::-1]", "gives back a Python list"),
        "a torch tensor": (RETURNS + "return torch.tensor(out[::-1])", "gives back a torch tensor"),
        "ints, from zeros_like": ("G = np.zeros_like(rewards)\ng = 0.0\n"
                                  "for t in reversed(range(len(rewards))):\n    g = rewards[t] + gamma * g\n"
                                  "    G[t] = g\nreturn G", "rounds its results to whole numbers"),

        "a reversed view, np.array(out)[::-1]": (RETURNS + "return np.array(out)[::-1]", "reversed view"),
        "scipy's lfilter, reversed": (
            "return lfilter([1.0], [1.0, -gamma], np.asarray(rewards, dtype=np.float64)[::-1])[::-1]",
            "reversed view"),
    },
    "normalise_returns": {
        "solution": (None, None),
        "by hand": ("T = len(returns)\nmean = sum(returns) / T\n"
                    "std = (sum((g - mean) ** 2 for g in returns) / T) ** 0.5\n"
                    "return np.array([(g - mean) / (std + 1e-8) for g in returns])", None),
        "float32": ("G = np.asarray(returns, dtype=np.float32)\nreturn (G - G.mean()) / (G.std() + np.float32(1e-8))",
                    None),
        "zeros for a constant return": ("std = returns.std()\nif std == 0:\n    return np.zeros_like(returns)\n"
                                        "return (returns - returns.mean()) / (std + 1e-8)", None),
        "a list": ("G = np.asarray(returns)\nreturn ((G - G.mean()) / (G.std() + 1e-8)).tolist()",
                   "gives back a Python list"),
        "a torch tensor": ("G = torch.as_tensor(returns)\nreturn (G - G.mean()) / (G.std(correction=0) + 1e-8)",
                           "gives back a torch tensor"),
        "in place": ("returns -= returns.mean()\nreturns /= returns.std() + 1e-8\nreturn returns",
                     "changes the returns it was given"),
        "ddof=1": ("return (returns - returns.mean()) / (returns.std(ddof=1) + 1e-8)", "over T - 1 steps"),
        "no 1e-8": ("return (returns - returns.mean()) / returns.std()", "guard against a zero spread is missing"),
    },
    "reinforce_loss": {
        "solution": (None, None),
        "weights in numpy": ("G = returns.numpy()\n"
                             "if baseline == 'none':\n    w = G\n"
                             "elif baseline == 'constant':\n    w = G - b\n"
                             "elif baseline == 'normalised':\n    w = (G - G.mean()) / (G.std() + 1e-8)\n"
                             "elif baseline == 'value':\n    w = G - values.detach().numpy()\n"
                             "else:\n    raise ValueError(baseline)\n"
                             "return -(log_probs * torch.as_tensor(w, dtype=log_probs.dtype)).mean()", None),
        "float64 weights, not cast": (WEIGHTS + "return -(log_probs * w).mean()", None),
        "a tensor of shape (1,)": (WEIGHTS + "return -(log_probs * w.to(log_probs.dtype)).mean().reshape(1)", None),
        "a Python float": (WEIGHTS + "return -(log_probs * w.to(log_probs.dtype)).mean().item()",
                           "return the torch tensor itself"),
        "a numpy number": (WEIGHTS + "return -(log_probs * w.to(log_probs.dtype)).mean().detach().numpy()",
                           "return the torch tensor itself"),
        "detached": (WEIGHTS + "return -(log_probs.detach() * w.to(log_probs.dtype)).mean()",
                     "no gradient flows back"),
    },
    "reinforce": {
        "solution": (None, None),
        "numpy floats": (loop("episode_returns.append(np.sum(rewards))"), None),
        "a numpy array": (loop(end="return np.array(episode_returns)"), None),
        "a tuple": (loop(end="return tuple(episode_returns)"), None),
        "a list of tensors": (loop("episode_returns.append(torch.tensor(rewards).sum())"), "torch tensors"),
        "a tensor": (loop(end="return torch.tensor(episode_returns)"), "gives back a torch tensor"),
        "a dict": (loop(end='return {"returns": episode_returns}'), "gives back a dict"),
        "a deque": (loop(end="return collections.deque(episode_returns)"), "gives back a deque"),
        "done set once": ("done = False\n" + loop().replace("states, zs, rewards, done = [], [], [], False",
                                                            "states, zs, rewards = [], [], []"), "had no steps at all"),
        "reseeded every episode": (loop().replace("env.reset(seed=seed) if episode == 0 else env.reset()",
                                                  "env.reset(seed=seed + episode)"), "reseeded at every episode"),
        "the rng made anew": (loop().replace("    states, zs, rewards, done", "    rng = np.random.default_rng(seed)\n"
                                             "    states, zs, rewards, done"), "made anew"),
    },
    "gaussian_log_prob": {
        "solution": (None, None),
        "torch.distributions": ("return torch.distributions.Normal(mu, sigma).log_prob(a)", None),
        "float32": (f"return ({LOG_PROB}).float()", None),
        "sqrt(2 pi) sigma": ("return -(a - mu) ** 2 / (2 * sigma**2) - torch.log(sigma * math.sqrt(2 * math.pi))",
                             None),
        "np.log on sigma": ("return -0.5 * ((a - mu) / sigma) ** 2 - np.log(sigma) - 0.5 * np.log(2 * np.pi)",
                            "torch functions"),
    },
    "gaussian_score_mu": {
        "solution": (None, None),
        "float32": ("return ((a - mu) / sigma**2).float()", None),
        "torch.div": ("return torch.div(a - mu, torch.square(sigma))", None),
        "a numpy array": ("return ((a - mu) / sigma**2).numpy()", "return a torch tensor"),
        "a list": ("return ((a - mu) / sigma**2).tolist()", "return a torch tensor"),
    },
    "optimal_baseline": {
        "solution": (None, None),
        "means": ("return (scores**2 * rewards).mean() / (scores**2).mean()", None),
        "float32": ("w = scores.float() ** 2\nreturn (w * rewards.float()).sum() / w.sum()", None),
        "a Python float": ("w = scores**2\nreturn ((w * rewards).sum() / w.sum()).item()", "0-d tensor"),
        "a numpy number": ("return np.average(rewards.numpy(), weights=scores.numpy() ** 2)", "0-d tensor"),
        "a tensor of shape (1,)": ("w = scores**2\nreturn (w * rewards).sum(0, keepdim=True) / w.sum()", "shape (1,)"),
    },
    "squashed_log_prob": {
        "solution": (None, None),
        "TanhTransform": ("T = torch.distributions.transforms\n"
                          "tr = T.ComposeTransform([T.TanhTransform(), T.AffineTransform(0.0, bound)])\n"
                          "return log_prob_u - tr.log_abs_det_jacobian(u, tr(u))", None),
        "log cosh": ("return log_prob_u - math.log(bound) + 2.0 * torch.log(torch.cosh(u))", None),
        "float32": (f"return ({SQUASH}).float()", None),
        "the identity as it stands": (
            "e = torch.exp(-2 * u)\nreturn log_prob_u - math.log(bound) - torch.log(4 * e / (1 + e) ** 2)",
            "as it stands"),
    },
    "penalised_reward": {
        "solution": (None, None),
        "numpy float": ('return np.float64(reward) - coef * np.square(info["force"])', None),
        "0-d array": ('return np.asarray(reward - coef * info["force"] ** 2)', None),
        "0-d tensor": ('return torch.tensor(reward - coef * info["force"] ** 2)', None),
        "float32": ('return np.float32(reward - coef * info["force"] ** 2)', None),
        "an array of one": ('return np.array([reward - coef * info["force"] ** 2])', "return one number"),
        "atleast_1d": ('return reward - coef * np.atleast_1d(info["force"]) ** 2', "return one number"),
        "the reward taken as 1": ('return 1.0 - coef * info["force"] ** 2', "survival reward is one"),
    },
    "log_softmax": {
        "solution": (None, None),
        "torch": ("x = torch.as_tensor(h, dtype=torch.float64) / temperature\nreturn torch.log_softmax(x, dim=-1)",
                  None),
        "float32": ("x = np.asarray(h, dtype=np.float32) / temperature\n"
                    "x = x - x.max(axis=-1, keepdims=True)\n"
                    "return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))", None),
        "logaddexp": ("x = np.asarray(h) / temperature\nreturn x - np.logaddexp.reduce(x, axis=-1, keepdims=True)",
                      None),
        "a list": ("x = np.asarray(h, dtype=np.float64) / temperature\n"
                   "x = x - x.max(axis=-1, keepdims=True)\n"
                   "return (x - np.log(np.exp(x).sum(axis=-1, keepdims=True))).tolist()", "returned a list"),
    },
    "categorical_log_prob": {
        "solution": (None, None),
        "torch gather": ("lp = torch.log_softmax(torch.as_tensor(h) / temperature, -1)\n"
                         "return lp.gather(-1, torch.as_tensor(actions)[:, None]).squeeze(-1)", None),
        "take_along_axis": ("lp = log_softmax(h, temperature)\n"
                            "return np.take_along_axis(lp, np.asarray(actions)[:, None], axis=1)[:, 0]", None),
        "one-hot": ("lp = log_softmax(h, temperature)\nreturn (np.eye(lp.shape[1])[actions] * lp).sum(-1)", None),
        "float32": ("lp = log_softmax(h, temperature)\n"
                    "return lp[np.arange(len(actions)), actions].astype(np.float32)", None),
        "shape (B, 1)": ("lp = log_softmax(h, temperature)\n"
                         "return np.take_along_axis(lp, np.asarray(actions)[:, None], axis=1)", "drop the last axis"),
    },
    "softmax_entropy": {
        "solution": (None, None),
        "torch Categorical": ("logits = torch.as_tensor(h) / temperature\n"
                              "return torch.distributions.Categorical(logits=logits).entropy()", None),
        "float32": ("lp = log_softmax(np.asarray(h, dtype=np.float32), temperature).astype(np.float32)\n"
                    "return -(np.exp(lp) * lp).sum(axis=-1)", None),
        "np.where on the probabilities": ("p = np.exp(log_softmax(h, temperature))\n"
                                          "return -np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0).sum(-1)",
                                          None),
        "a list or a float": ("lp = log_softmax(h, temperature)\nH = -(np.exp(lp) * lp).sum(axis=-1)\n"
                              "return H.tolist() if H.ndim else float(H)", None),
        "per action": ("lp = log_softmax(h, temperature)\nreturn -np.exp(lp) * lp", "for each action"),
        "keepdims": ("lp = log_softmax(h, temperature)\nreturn -(np.exp(lp) * lp).sum(axis=-1, keepdims=True)",
                     "drop keepdims=True"),
        "0 log 0": ("p = np.exp(log_softmax(h, temperature))\nreturn -(p * np.log(p)).sum(axis=-1)", "0 log 0 = 0"),
        "T = inf special-cased, per state": ("if np.isinf(temperature):\n"
                                             "    return np.full(np.shape(h)[:-1], np.log(np.shape(h)[-1]))\n"
                                             "lp = log_softmax(h, temperature)\nreturn -(np.exp(lp) * lp).sum(axis=-1)",
                                             None),
        "T = inf special-cased, one number": ("if temperature == np.inf:\n    return np.log(np.shape(h)[-1])\n"
                                              "lp = log_softmax(h, temperature)\n"
                                              "return -(np.exp(lp) * lp).sum(axis=-1)",
                                              "one number for the whole batch"),
        "T = inf special-cased, len(h)": ("if temperature == np.inf:\n    return np.log(len(h))\n"
                                          "lp = log_softmax(h, temperature)\nreturn -(np.exp(lp) * lp).sum(axis=-1)",
                                          "counts the states"),
    },
    "td_advantage": {
        "solution": (None, None),
        "a torch tensor": (TD + "return torch.as_tensor(delta)", None),
        "float32": (TD + "return delta.astype(np.float32)", None),
        "a list": (TD + "return delta.tolist()", None),
        "np.where": ("return (np.asarray(rewards) + np.where(terminated, 0.0, gamma * np.asarray(next_values))\n"
                     "        - np.asarray(values))", None),
        "a column": (TD + "return delta[:, None]", "shape"),
    },
    "StopAtMeanReturn": {
        "solution": (None, None),
        "with logger.record": (CALLBACK + 'if self.returns:\n'
                               '    self.logger.record("rollout/mean_last", float(np.mean(self.returns[-10:])))\n'
                               + STOP, None),
        "np.append": ('for info in self.locals["infos"]:\n'
                      '    if "episode" in info:\n'
                      '        self.steps = np.append(self.steps, self.num_timesteps)\n'
                      '        self.returns = np.append(self.returns, info["episode"]["r"])\n' + STOP, None),
        "sums the rewards": ('if not hasattr(self, "running"):\n'
                             '    self.running = np.zeros(len(self.locals["rewards"]))\n'
                             'self.running += self.locals["rewards"]\n'
                             'for i in np.flatnonzero(self.locals["dones"]):\n'
                             '    self.steps.append(self.num_timesteps)\n'
                             '    self.returns.append(float(self.running[i]))\n'
                             '    self.running[i] = 0.0\n' + STOP, None),
        "a deque": ('if not isinstance(self.returns, collections.deque):\n'
                    '    self.steps, self.returns = collections.deque(), collections.deque()\n'
                    + CALLBACK + "return not (len(self.returns) >= self.window\n"
                    "            and np.mean(list(self.returns)[-self.window:]) >= self.threshold)", "keep it a list"),
    },
}
CELL_IMPORTS = {  # an import a student would add to the exercise cell (notebook 01 does not import numpy)
    ("discounted_returns", "scipy's lfilter, reversed"): "from scipy.signal import lfilter\n\n",
    ("reinforce", "a deque"): "import collections\n\n",
    ("StopAtMeanReturn", "a deque"): "import collections\n\n",
    ("gaussian_log_prob", "np.log on sigma"): "import numpy as np\n\n",
    ("optimal_baseline", "a numpy number"): "import numpy as np\n\n",
    ("euler_step", "a torch tensor"): "import torch\n\n",
}


def answer_source(name: str, answer_id: str) -> str | None:
    body = ANSWERS[name][answer_id][0]
    if body is None:
        return None
    return CELL_IMPORTS.get((name, answer_id), "") + replace_body(name, body)


ACCEPTED = [(n, a) for n, table in ANSWERS.items() for a, (_, words) in table.items() if words is None]
REJECTED = [(n, a) for n, table in ANSWERS.items() for a, (_, words) in table.items() if words is not None]


def test_every_exercise_of_these_notebooks_is_covered():
    assert set(ANSWERS) == set(NOTEBOOK_OF) == set(EXERCISES)
    for name in ANSWERS:
        assert len([a for a, (_, w) in ANSWERS[name].items() if w is None]) >= 3, name


@pytest.mark.parametrize("name", list(NOTEBOOK_OF))
def test_the_plan_runs_the_cells_that_use_the_exercise(name):
    """The later cells that call the function are in the plan; the studies are not."""
    p = plan(name)
    code = p.code
    callers = [k for k in range(p.check + 1, len(code)) if name in code[k].reads]
    assert callers, f"no later cell of {NOTEBOOK_OF[name]} uses {name}"
    assert set(callers) <= set(p.users)
    studies = r"\b(nb0\d|study)\.(study|sb3|reinforce|actor_critic|variants|lr_sweep|centre_and_scale|untrained)\("
    assert not any(re.search(studies, code[k].source) for k in p.run)


@pytest.mark.parametrize("name, answer_id", ACCEPTED, ids=[f"{n}: {a}" for n, a in ACCEPTED])
def test_an_accepted_answer_runs_the_later_cells(name, answer_id):
    namespace = run_with(name, answer_source(name, answer_id))
    assert namespace[name] is not None


@pytest.mark.parametrize("name, answer_id", REJECTED, ids=[f"{n}: {a}" for n, a in REJECTED])
def test_an_answer_the_later_cells_cannot_use_is_rejected_by_the_check(name, answer_id):
    with pytest.raises(ExerciseFailed, match=re.escape(ANSWERS[name][answer_id][1])):
        run_with(name, answer_source(name, answer_id))


# ------------------------------------------------------------ the test can fail
def values_only(name: str):
    """A check that compares values only, through ``as_array`` (an array of one counts as one number)."""
    import helpers.checks as checks

    reference, _ = checks.lookup(name)
    if name == "gaussian_score_mu":
        import torch

        a, mu, sigma = torch.linspace(-2, 2, 9, dtype=torch.float64), torch.tensor(0.3), torch.tensor(1.5)
        return [lambda fn: compare(fn(a, mu, sigma), reference(a, mu, sigma).numpy(), "score")]
    if name == "optimal_baseline":
        import torch

        s, r = torch.linspace(-2, 2, 9, dtype=torch.float64), torch.linspace(0, 3, 9, dtype=torch.float64)
        return [lambda fn: compare(np.reshape(as_array(fn(s, r)), ()), reference(s, r).numpy(), "b*")]
    if name == "penalised_reward":
        info = {"force": -2.0, "requested_force": -2.0, "clipped": False}
        return [lambda fn: compare(np.reshape(as_array(fn(1.0, info, 0.1)), ()), np.array(0.6), "r")]
    raise KeyError(name)


WEAKENED = [("gaussian_score_mu", "a numpy array"), ("optimal_baseline", "a Python float"),
            ("optimal_baseline", "a tensor of shape (1,)"), ("penalised_reward", "an array of one")]


@pytest.mark.parametrize("name, answer_id", WEAKENED, ids=[f"{n}: {a}" for n, a in WEAKENED])
def test_a_check_that_lets_a_wrong_type_through_fails_here(name, answer_id, monkeypatch):
    """With the check weakened to values only, the wrong-type answer passes it and breaks a later cell."""
    module, _, cases = EXERCISES[name]
    monkeypatch.setattr(f"helpers.checks.{module}.{cases}", values_only(name))
    with pytest.raises(LaterCellFailed, match=r"cell \d+ failed with the accepted answer"):
        run_with(name, answer_source(name, answer_id))
