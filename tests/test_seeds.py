"""helpers.seeds: the streams are disjoint, out-of-range input raises, and no other module does seed arithmetic."""

from __future__ import annotations

import ast
from pathlib import Path

import gymnasium as gym
import pytest

from helpers import seeds

ROOT = Path(__file__).resolve().parents[1]
HELPERS = ROOT / "helpers"
STREAMS = ("training", "test", "evaluation", "probe")


def stream_set(stream: str) -> set[int]:
    return {seeds.seed_of(stream, s, i) for s in range(seeds.SEEDS) for i in range(seeds.INDICES)}


def test_the_layout_of_the_docstring():
    assert [seeds.training(3), seeds.training(3, copy=2), seeds.training(99, copy=999)] == [3, 203, 99_999]
    assert [seeds.test(0), seeds.test(3, 7), seeds.test(42)] == [100_000, 103_007, 142_000]
    assert [seeds.evaluation(0), seeds.evaluation(4, 1)] == [200_000, 204_001]
    assert [seeds.probe(0), seeds.probe(99, 999)] == [300_000, 399_999]
    assert seeds.first("test", 2, 3) == [102_000, 102_001, 102_002]
    assert seeds.first("probe", 2, 0) == []


def test_streams_are_pairwise_disjoint_and_one_to_one():
    sets = {name: stream_set(name) for name in STREAMS}
    for name, values in sets.items():
        assert len(values) == seeds.SEEDS * seeds.INDICES, f"{name}: two (seed, index) pairs share a seed"
    for a in STREAMS:
        for b in STREAMS:
            if a < b:
                assert not sets[a] & sets[b], f"{a} and {b} share seeds"
    assert min(sets["training"]) == 0 and max(sets["probe"]) == 399_999


@pytest.mark.parametrize("stream", STREAMS)
@pytest.mark.parametrize(("seed", "i", "match"), [
    (-1, 0, "seed must be in"), (100, 0, "seed must be in"), (0, -1, "index must be in"), (0, 1000, "index must be in"),
    (1.0, 0, "seed must be an integer"), (True, 0, "seed must be an integer"), (0, "1", "index must be an integer"),
])
def test_out_of_range_seeds_and_indices_raise(stream: str, seed, i, match: str):
    with pytest.raises(ValueError, match=match):
        seeds.seed_of(stream, seed, i)


def test_bad_stream_and_count_raise():
    with pytest.raises(ValueError, match="unknown seed stream 'eval'"):
        seeds.seed_of("eval", 0)
    with pytest.raises(ValueError, match="n must be an integer in"):
        seeds.first("test", 0, 1001)
    with pytest.raises(ValueError, match="seed must be in"):
        seeds.first("test", 100, 0)
    with pytest.raises(ValueError, match="index must be in"):
        seeds.training(0, copy=1000)


# ------------------------------------------------------- no seed arithmetic elsewhere
def operand_names(node: ast.AST) -> list[str]:
    """The names an arithmetic operand is made of, looking through ``int(...)`` but not into other calls
    (``default_rng(seed).normal() * 2`` computes with a draw, not with the seed)."""
    if isinstance(node, ast.Name):
        return [node.id]
    if isinstance(node, ast.Attribute):
        return [node.attr]
    if isinstance(node, ast.Call):
        is_int = isinstance(node.func, ast.Name) and node.func.id == "int"
        return [name for arg in node.args for name in operand_names(arg)] if is_int else []
    return [name for child in ast.iter_child_nodes(node) for name in operand_names(child)]


def seed_arithmetic(source: str) -> list[tuple[int, str]]:
    """(line, expression) of every +, - or * whose operands name a seed (``seed``, ``self.seed``, ``n_seeds``...),
    and of every ``seed=`` argument computed by arithmetic (``seed=50_000 + k``)."""
    hits = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.keyword) and node.arg and "seed" in node.arg and isinstance(node.value, ast.BinOp):
            hits.append((node.value.lineno, ast.unparse(node)))
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)):
            if any("seed" in name.lower() for name in operand_names(node)):
                hits.append((node.lineno, ast.unparse(node)))
    return hits


@pytest.mark.parametrize("planted", [
    "env.reset(seed=10_000 + seed)",
    "lengths[i] = run_episode(env, act, seed=seed * 100_000 + i).length",
    "eval_env = make_eval_env(int(seed) + 10_000, 4)",
    "ep = episode_forces(policy, env, seed=self.seed + i)",
    "ep = episode_forces(policy, probe_env, seed=50_000 + k, deterministic=False)",
])
def test_the_scan_catches_seed_arithmetic(planted: str):
    assert seed_arithmetic(f"x = 1\n{planted}\n") != []
    assert seed_arithmetic(f"x = 1\n{planted}\n")[0][0] == 2


def test_the_scan_passes_the_streams():
    clean = ("env.reset(seed=seeds.test(seed, i))\nrng = np.random.default_rng([seed, 3, k])\n"
             "noise = 2.0 * np.random.default_rng(seed).standard_normal(3)\n")
    assert seed_arithmetic(clean) == []


STUDENTS_SLIP = "# seed arithmetic: the student's slip"
"""The mark of the one place seed arithmetic is the point: a check replaying a student's mistake."""


def test_no_module_but_seeds_does_seed_arithmetic():
    """helpers/ (and the benchmarks, which use it) take every env seed from helpers.seeds."""
    files = sorted(p for p in [*HELPERS.rglob("*.py"), *(ROOT / "benchmarks").rglob("*.py")] if p.name != "seeds.py")
    assert len(files) > 20 and HELPERS / "reinforce.py" in files  # the scan sees the package
    found = {}
    for p in files:
        lines = p.read_text().splitlines()
        hits = [(n, e) for n, e in seed_arithmetic(p.read_text()) if STUDENTS_SLIP not in lines[n - 1]]
        if hits:
            found[str(p.relative_to(ROOT))] = hits
    assert found == {}, "compute env seeds with helpers.seeds"


# ------------------------------------------------- the trainers reset from the streams
class Spy(gym.Wrapper):
    """Records the seed of every reset of the env it wraps (``resets``, one list per env made)."""

    resets: list[list[int | None]] = []

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.mine: list[int | None] = []
        Spy.resets.append(self.mine)

    def reset(self, *, seed=None, options=None):
        self.mine.append(seed)
        return self.env.reset(seed=seed, options=options)


@pytest.fixture
def spied(monkeypatch):
    """Every env the trainers make is spied on; returns the list of each env's reset seeds, in order of creation."""
    from helpers import actor_critic, reinforce, wrappers
    from helpers.studies import nb04, nb05

    def make(*args, **kwargs):
        return Spy(wrappers.make_env(*args, **kwargs))

    for module in (actor_critic, reinforce, nb04, nb05):
        monkeypatch.setattr(module, "make_env", make)
    Spy.resets = []
    return Spy.resets


def seeded(resets: list[int | None]) -> list[int]:
    return [s for s in resets if s is not None]


def test_reinforce_resets_from_the_training_and_test_streams(spied):
    from helpers.reinforce import ReinforceConfig, train

    train(ReinforceConfig(episodes=3, test_episodes=4), seed=6)
    training, test, stochastic_test = spied
    assert seeded(training) == [6] and len(training) == 3  # seeded once, then the stream runs on
    assert test == [106_000, 106_001, 106_002, 106_003]
    assert stochastic_test == test  # the policy that acted in training, on the same starts


def test_actor_critic_resets_from_the_three_streams(spied):
    from helpers.actor_critic import ActorCriticConfig, train

    train(ActorCriticConfig(total_steps=200, n_steps=32, eval_every=100, eval_episodes=2, test_episodes=2), seed=3)
    training, *evaluation, test, stochastic_test = spied
    assert seeded(training) == [3]
    # one env copy per evaluation episode, each seeded at the first evaluation only, as SB3's evaluation copies
    assert [seeded(copy) for copy in evaluation] == [[203_000], [203_001]] and len(evaluation[0]) > 2
    assert test == stochastic_test == [103_000, 103_001]


def test_reinforce_evaluations_of_notebook_05_and_the_probes_of_notebook_04(spied):
    from helpers import discrete
    from helpers.reinforce import ReinforceConfig
    from helpers.studies import nb04, nb05

    nb05.train_reinforce(nb05.ReinforceEval(ReinforceConfig(episodes=2, test_episodes=1), eval_episodes=2), seed=1)
    *evaluation, training, test, stochastic_test = spied
    assert [seeded(copy) for copy in evaluation] == [[201_000], [201_001]]
    assert seeded(training) == [1] and test == stochastic_test == [101_000]
    spied.clear()
    nb04.episode_log_ratios(discrete.EpsilonGreedyPolicy(epsilon=0.1), episodes=3, seed=2)
    assert spied == [[302_000, 302_001, 302_002]]
