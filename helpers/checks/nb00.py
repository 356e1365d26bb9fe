"""Hidden cases of notebook 00: one explicit-Euler step of the course's cart-pole.

The student writes ``euler_step(state, force) -> next_state``: clip the
requested force to [-1, 1] N, compute the accelerations, then move positions
with the OLD velocities and velocities with the accelerations (explicit
Euler). The right answers come from the env itself (``ContinuousCartPoleEnv``
started in the case's state), so the dynamics are written in one place. The
hints recognise the usual slips by comparing the student's answer with the
env run in the slipped way: force not clipped, clipped to 10 N (the course's
unused ``force_mag``), the force's sign flipped, the full pole length used
where the equations take half of it, semi-implicit Euler.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from helpers.checks import Case
from helpers.envs import ContinuousCartPoleEnv

TAU = ContinuousCartPoleEnv.tau
ATOL, RTOL = 1e-8, 1e-6  # float32 arithmetic passes, every slip below is far larger
NAMES = ("x", "x_dot", "theta", "theta_dot")


def _env_step(
    state: np.ndarray, force: float, force_bound: float | None = 1.0, length: float | None = None
) -> np.ndarray:
    """The env's next state from ``state`` under ``force`` (optionally with another bound or pole length)."""
    env = ContinuousCartPoleEnv(force_bound=force_bound)
    if length is not None:  # instance attributes shadow the class constants
        env.length = length
        env.polemass_length = env.masspole * length
    env.reset(options={"state": np.asarray(state, dtype=np.float64)})
    obs, *_ = env.step(np.array([force], dtype=np.float64))
    return obs


def reference_euler_step(state: np.ndarray, force: float) -> np.ndarray:
    """The reference answer: the env's own step (force clipped to +-1 N), shape ``(4,)``."""
    return _env_step(state, float(force))


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.allclose(a, b, atol=ATOL, rtol=RTOL))


def _fmt(v: np.ndarray, digits: int = 6) -> str:
    return "[" + ", ".join(f"{x:.{digits}g}" for x in np.asarray(v).reshape(-1)) + "]"


def _diagnose(fn: Callable[..., object], state: list[float], force: float, where: str) -> str | None:
    """None if ``fn(state, force)`` is the env's next state, else the most specific hint."""
    s = np.array(state, dtype=np.float64)
    got_raw = fn(s.copy(), force)
    if got_raw is None:
        return "euler_step returned None: return the next state as an array of 4 numbers"
    try:
        got = np.asarray(got_raw, dtype=np.float64)
    except (TypeError, ValueError):
        return f"euler_step should return an array of 4 numbers, got {type(got_raw).__name__}"
    if got.shape != (4,):
        return f"euler_step returned shape {got.shape}, expected (4,): [x, x_dot, theta, theta_dot] after one step"
    if not np.all(np.isfinite(got)):
        return f"euler_step returned NaN or infinity {where}"
    want = reference_euler_step(s, force)
    if _close(got, want):
        return None

    # positions: explicit Euler moves them with the velocities of the state given
    pos = [0, 2]
    if not _close(got[pos], want[pos]):
        semi = np.array([s[0] + TAU * got[1], s[2] + TAU * got[3]])
        if _close(got[pos], semi):
            return (
                "x and theta moved with the NEW velocities (semi-implicit Euler): explicit Euler uses the old "
                "ones, x' = x + tau x_dot and theta' = theta + tau theta_dot"
            )
        return (
            f"x' and theta' are wrong {where}: explicit Euler gives x' = x + tau x_dot, "
            "theta' = theta + tau theta_dot"
        )

    # velocities: compare with the env run with the usual slips
    slips = []
    if abs(force) > 1.0:
        slips.append((_env_step(s, force, force_bound=None), f"the force was not clipped: {force:g} N must become "
                      f"{np.clip(force, -1, 1):g} N (the course's bound is +-1 N)"))
        slips.append((_env_step(s, force, force_bound=10.0), "the force was clipped to +-10 N: the course's bound is "
                      "+-1 N (its force_mag = 10 is never used)"))
    if force != 0.0:
        slips.append((_env_step(s, -force), "the force has the wrong sign: a positive F pushes the cart towards +x"))
    slips.append((_env_step(s, force, length=1.0), "l is HALF the pole's length, 0.5 m (you used 1.0 m)"))
    for variant, hint in slips:
        if _close(got, variant):
            return hint
    bad = [NAMES[i] for i in (1, 3) if not np.isclose(got[i], want[i], atol=ATOL, rtol=RTOL)]
    return (
        f"{' and '.join(bad)} wrong {where}: got {_fmt(got, 9)}, expected {_fmt(want, 9)}; check the accelerations "
        "(temp, theta_acc, x_acc) against the equations"
    )


def case_rest_stays_at_rest(fn: Callable[..., object]) -> str | None:
    """Upright, still, no force: nothing moves."""
    return _diagnose(fn, [0.0, 0.0, 0.0, 0.0], 0.0, "at rest with F = 0 (nothing should move)")


def case_input_not_changed(fn: Callable[..., object]) -> str | None:
    """The state passed in must not be modified in place."""
    s = np.array([0.1, 0.5, 0.02, -0.3])
    before = s.copy()
    fn(s, 0.3)
    if not np.array_equal(s, before):
        return "euler_step changed the state it was given: compute a new array and leave `state` as it was"
    return None


def case_positions_use_old_velocities(fn: Callable[..., object]) -> str | None:
    """Pole upright but turning, cart moving: the positions move by tau times the velocities."""
    return _diagnose(fn, [0.1, 0.5, 0.0, -0.3], 0.3, "from s = [0.1, 0.5, 0.0, -0.3] with F = 0.3 N")


def case_force_on_upright_pole(fn: Callable[..., object]) -> str | None:
    """Pole upright and still: only F acts (sin 0 = 0, cos 0 = 1)."""
    return _diagnose(fn, [0.0, 0.0, 0.0, 0.0], 0.5, "with the pole upright and still, F = 0.5 N (only F acts)")


def case_force_is_clipped(fn: Callable[..., object]) -> str | None:
    for force in (20.0, -3.0):
        hint = _diagnose(fn, [0.0, 0.2, 0.0, 0.0], force, f"with a requested force of {force:g} N")
        if hint:
            return hint
    return None


def case_gravity_on_tilted_pole(fn: Callable[..., object]) -> str | None:
    """No force, pole tilted and still: only gravity acts."""
    return _diagnose(fn, [0.0, 0.0, 0.1, 0.0], 0.0, "with the pole tilted to 0.1 rad and no force (only gravity acts)")


def case_turning_pole(fn: Callable[..., object]) -> str | None:
    """A fast-turning pole: the m_p l theta_dot^2 sin(theta) term matters."""
    hint = _diagnose(fn, [0.2, -0.4, -0.15, 2.0], 0.0, "with the pole turning (theta_dot = 2 rad/s)")
    if hint and hint.startswith(("x_dot", "theta_dot")):
        return hint + ", in particular the m_p l theta_dot^2 sin(theta) term"
    return hint


def case_random_states(fn: Callable[..., object]) -> str | None:
    rng = np.random.default_rng(2023)
    for _ in range(5):
        state = [float(v) for v in rng.uniform([-2, -2, -0.2, -2], [2, 2, 0.2, 2])]
        force = float(rng.uniform(-2.0, 2.0))
        hint = _diagnose(fn, state, force, f"from s = {_fmt(np.array(state))} with F = {force:.4g} N")
        if hint:
            return hint
    return None


EULER_STEP_CASES: list[Case] = [
    case_rest_stays_at_rest,
    case_input_not_changed,
    case_positions_use_old_velocities,
    case_force_on_upright_pole,
    case_force_is_clipped,
    case_gravity_on_tilted_pole,
    case_turning_pole,
    case_random_states,
]
