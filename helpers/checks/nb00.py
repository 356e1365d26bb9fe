"""Hidden cases of notebook 00: one explicit-Euler step of the course's cart-pole.

The student writes ``euler_step(state, force) -> next_state``: clip the
requested force to [-1, 1] N, compute the accelerations, then move positions
with the OLD velocities and velocities with the accelerations (explicit
Euler). The right answers come from the env itself (``ContinuousCartPoleEnv``
started in the case's state), so the dynamics are defined in one place.

When an answer is wrong, the case recomputes the step with each of the usual
slips (``_slipped_step``, the same equations with one thing changed) and names
the slip the answer equals (``helpers.checks.diagnose``): the force not clipped, clipped one way only, to
10 N, replaced by its sign, or of the wrong sign; gravity of the wrong sign,
missing, or 9.81; the pole's mass where the cart's goes (or the reverse) in
each term; the full pole length for the half length; the spin term missing;
x_acc without theta_acc (computed before it); the accelerations from the moved
pole; degrees; sin and cos swapped; semi-implicit Euler; another time step or
none; the state's order; the derivative returned instead of the next state.
A test keeps ``_slipped_step`` without slips equal to the env's step.

The notebook feeds each result back into ``euler_step`` (it replays an episode),
so one case does that too.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from helpers.checks import Case
from helpers.checks.diagnose import diagnose
from helpers.envs import ContinuousCartPoleEnv

TAU = ContinuousCartPoleEnv.tau
GRAVITY = ContinuousCartPoleEnv.gravity
M_CART = ContinuousCartPoleEnv.masscart
M_POLE = ContinuousCartPoleEnv.masspole
HALF_LENGTH = ContinuousCartPoleEnv.length
ATOL, RTOL = 1e-8, 1e-6  # float32 arithmetic passes, every slip below is far larger
NAMES = ("x", "x_dot", "theta", "theta_dot")


def _env_step(state: np.ndarray, force: float) -> np.ndarray:
    """The env's next state from ``state`` under ``force`` (clipped to the course's 1 N)."""
    env = ContinuousCartPoleEnv(force_bound=1.0)
    env.reset(options={"state": np.asarray(state, dtype=np.float64)})
    obs, *_ = env.step(np.array([force], dtype=np.float64))
    return obs


def reference_euler_step(state: np.ndarray, force: float) -> np.ndarray:
    """The reference answer: the env's own step (force clipped to +-1 N), shape ``(4,)``."""
    return _env_step(state, float(force))


# ------------------------------------------------------------ the usual slips
FORCES: dict[str, Callable[[float], float]] = {
    "clip": lambda f: min(max(f, -1.0), 1.0),
    "none": lambda f: f,
    "clip10": lambda f: min(max(f, -10.0), 10.0),
    "upper": lambda f: min(f, 1.0),
    "lower": lambda f: max(f, -1.0),
    "zero_one": lambda f: min(max(f, 0.0), 1.0),
    "abs": lambda f: min(abs(f), 1.0),
    "sign": lambda f: float(np.sign(f)),
    "minus": lambda f: -min(max(f, -1.0), 1.0),
}


def _slipped_step(state: np.ndarray, force: float, **slip: Any) -> np.ndarray:
    """The course's explicit-Euler step written out, with one of the usual slips switched on by keyword.

    Keywords (default: the right step): ``clip`` (a key of ``FORCES``), ``gravity``,
    ``length`` (everywhere), ``spin`` (the m_p l theta_dot^2 sin term), ``spin_mass``,
    ``temp_mass`` (temp's divisor), ``denom`` (theta_acc's denominator), ``x_acc``
    (its form), ``angle`` (``"deg"``: sin of degrees; ``"to_deg"``), ``swap_trig``,
    ``moved`` (accelerations from theta + tau theta_dot), ``semi`` (semi-implicit),
    ``tau``.
    """
    g = slip.get("gravity", GRAVITY)
    ell = slip.get("length", HALF_LENGTH)
    tau = slip.get("tau", TAU)
    mp, mc, mt = M_POLE, M_CART, M_CART + M_POLE
    f = FORCES[slip.get("clip", "clip")](float(force))
    x, x_dot, theta, theta_dot = (float(v) for v in state)
    th = theta + tau * theta_dot if slip.get("moved") else theta
    ang = {"rad": th, "deg": np.deg2rad(th), "to_deg": np.rad2deg(th)}[slip.get("angle", "rad")]
    sin, cos = (np.cos(ang), np.sin(ang)) if slip.get("swap_trig") else (np.sin(ang), np.cos(ang))
    spin_mass = {"pole": mp, "cart": mc, "total": mt}[slip.get("spin_mass", "pole")]
    spin = spin_mass * ell * theta_dot**2 * sin if slip.get("spin", True) else 0.0
    temp = (f + spin) / {"total": mt, "cart": mc, "pole": mp}[slip.get("temp_mass", "total")]
    denom = {
        "right": ell * (4 / 3 - mp * cos**2 / mt),
        "cart": ell * (4 / 3 - mc * cos**2 / mt),
        "no_cos2": ell * (4 / 3 - mp / mt),
        "no_total": ell * (4 / 3 - mp * cos**2),
        "plus": ell * (4 / 3 + mp * cos**2 / mt),
        "brackets": ell * 4 / 3 - mp * cos**2 / mt,
    }[slip.get("denom", "right")]
    theta_acc = (g * sin - cos * temp) / denom
    x_acc = {
        "right": temp - mp * ell * theta_acc * cos / mt,
        "before_theta_acc": temp,
        "cart": temp - mp * ell * theta_acc * cos / mc,
        "cart_mass": temp - mc * ell * theta_acc * cos / mt,
        "plus": temp + mp * ell * theta_acc * cos / mt,
        "no_cos": temp - mp * ell * theta_acc / mt,
    }[slip.get("x_acc", "right")]
    x_dot_new, theta_dot_new = x_dot + tau * x_acc, theta_dot + tau * theta_acc
    if slip.get("semi"):
        return np.array([x + tau * x_dot_new, x_dot_new, theta + tau * theta_dot_new, theta_dot_new])
    return np.array([x + tau * x_dot, x_dot_new, theta + tau * theta_dot, theta_dot_new])


_MASSES = "(M_CART + M_POLE)"
SLIPS: list[tuple[dict[str, Any], str]] = [
    ({"clip": "none"}, "the force was not clipped: {force:g} N must become {clipped:g} N (the course's bound is "
                        "+-1 N): f = min(max(force, -1), 1)"),
    ({"clip": "clip10"}, "the force was clipped to +-10 N: the course's bound is +-1 N (its force_mag = 10 is "
                          "never used)"),
    ({"clip": "upper"}, "the force was clipped only from above: {force:g} N must become {clipped:g} N, clip both "
                         "ways, f = min(max(force, -1), 1)"),
    ({"clip": "lower"}, "the force was clipped only from below: {force:g} N must become {clipped:g} N, clip both "
                         "ways, f = min(max(force, -1), 1)"),
    ({"clip": "zero_one"}, "the force was clipped to [0, 1] N: a negative force pushes the cart towards -x, clip to "
                            "[-1, 1] N"),
    ({"clip": "abs"}, "the force lost its sign (abs): clip it to [-1, 1] N, a negative force pushes towards -x"),
    ({"clip": "sign"}, "you applied the force's sign (+-1 N) instead of the force: clipping changes only forces "
                        "beyond +-1 N, {force:g} N is applied as it is"),
    ({"clip": "minus"}, "the force has the wrong sign: a positive F pushes the cart towards +x"),
    ({"gravity": -GRAVITY}, "gravity has the wrong sign: it pulls a tilted pole further over, theta_acc has "
                            "+G * sin(theta) (G = 9.8, positive)"),
    ({"gravity": 0.0}, "gravity is missing: theta_acc = (G sin(theta) - cos(theta) temp) / (...)"),
    ({"gravity": 9.81}, "your numbers match g = 9.81: use the env's constant G = 9.8 m/s^2"),
    ({"gravity": 10.0}, "your numbers match g = 10: use the env's constant G = 9.8 m/s^2"),
    ({"length": 2 * HALF_LENGTH}, "l is HALF the pole's length, L = 0.5 m (you used 1.0 m), in every term"),
    ({"spin": False}, "the m_p l theta_dot^2 sin(theta) term is missing from temp: temp = (F + M_POLE L "
                      "theta_dot^2 sin(theta)) / (M_CART + M_POLE)"),
    ({"spin_mass": "cart"}, "the spin term uses the pole's mass: M_POLE * L * theta_dot^2 * sin(theta), not M_CART"),
    ({"spin_mass": "total"}, "the spin term uses the pole's mass: M_POLE * L * theta_dot^2 * sin(theta), not the "
                             "total mass"),
    ({"temp_mass": "cart"}, f"temp divides by the total mass {_MASSES}, not by M_CART alone"),
    ({"temp_mass": "pole"}, f"temp divides by the total mass {_MASSES}, not by M_POLE alone"),
    ({"denom": "cart"}, f"the pole's mass goes in theta_acc's denominator: L (4/3 - M_POLE cos^2(theta) / {_MASSES}) "
                        "(you used M_CART)"),
    ({"denom": "no_cos2"}, f"theta_acc's denominator is L (4/3 - M_POLE cos^2(theta) / {_MASSES}): the cos^2(theta) "
                           "is missing"),
    ({"denom": "no_total"}, f"theta_acc's denominator is L (4/3 - M_POLE cos^2(theta) / {_MASSES}): divide M_POLE "
                            "cos^2(theta) by the total mass"),
    ({"denom": "plus"}, f"theta_acc's denominator is L (4/3 MINUS M_POLE cos^2(theta) / {_MASSES})"),
    ({"denom": "brackets"}, "brackets in theta_acc's denominator: L * (4 / 3 - M_POLE * cos**2 / (M_CART + M_POLE)), "
                            "you wrote L * 4 / 3 - ..."),
    ({"x_acc": "before_theta_acc"}, "x_acc = temp - M_POLE L theta_acc cos(theta) / (M_CART + M_POLE) needs theta_acc: "
                                    "compute theta_acc first, then x_acc (yours equals temp, as if theta_acc were 0)"),
    ({"x_acc": "cart"}, f"x_acc divides M_POLE L theta_acc cos(theta) by the total mass {_MASSES}, not by M_CART"),
    ({"x_acc": "cart_mass"}, "x_acc's second term has the pole's mass: M_POLE L theta_acc cos(theta) / (M_CART + "
                             "M_POLE), not M_CART"),
    ({"x_acc": "plus"}, "x_acc = temp MINUS M_POLE L theta_acc cos(theta) / (M_CART + M_POLE): the sign of its second "
                        "term is wrong"),
    ({"x_acc": "no_cos"}, "x_acc = temp - M_POLE L theta_acc cos(theta) / (M_CART + M_POLE): the cos(theta) is "
                          "missing"),
    ({"moved": True}, "the accelerations must come from the state you were given: compute sin(theta) and cos(theta) "
                      "before moving theta (yours used theta + tau theta_dot, the new angle)"),
    ({"angle": "deg"}, "theta is already in radians: np.sin(theta), not np.sin(np.deg2rad(theta)) (no conversion "
                       "from degrees)"),
    ({"angle": "to_deg"}, "theta is in radians and np.sin takes radians: do not convert theta to degrees"),
    ({"swap_trig": True}, "sin and cos are swapped: the upright pole (theta = 0) has sin = 0, cos = 1"),
]


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.allclose(a, b, atol=ATOL, rtol=RTOL))


def _fmt(v: np.ndarray, digits: int = 6) -> str:
    return "[" + ", ".join(f"{x:.{digits}g}" for x in np.asarray(v).reshape(-1)) + "]"


def _as_state(got_raw: object) -> tuple[np.ndarray | None, str | None]:
    """The answer as a float64 array of shape (4,), or a hint about its type or shape."""
    if got_raw is None:
        return None, "euler_step returned None: return the next state as an array of 4 numbers"
    try:
        got = np.asarray(got_raw, dtype=np.float64)
    except (TypeError, ValueError):
        return None, f"euler_step should return an array of 4 numbers, got {type(got_raw).__name__}"
    if got.shape != (4,):
        return None, (f"euler_step returned shape {got.shape}, expected (4,): [x, x_dot, theta, theta_dot] after "
                      "one step")
    return got, None


def _check_step(fn: Callable[..., object], state: list[float], force: float, where: str,
                also: tuple[float, ...] = ()) -> str | None:
    """None if ``fn(state, force)`` is the env's next state, else the most specific hint.

    A slip of ``SLIPS`` is named only if it also explains the answers from ``state`` under the forces ``also``.
    """
    s = np.array(state, dtype=np.float64)
    got, hint = _as_state(fn(s.copy(), force))
    if hint:
        return hint
    assert got is not None
    want = reference_euler_step(s, force)
    return diagnose(got, want, _step_slips(fn, s, force, got, want, also), "euler_step", atol=ATOL, rtol=RTOL,
                    nonfinite=f"euler_step returned NaN or infinity {where}",
                    otherwise=lambda arr: _wrong_part(arr, want, where))


def _step_slips(fn: Callable[..., object], s: np.ndarray, force: float, got: np.ndarray, want: np.ndarray,
           also: tuple[float, ...]) -> Iterator[tuple[str, np.ndarray]]:
    """The slips, each with the next state it gives from ``s``: of the whole step, of the positions, then ``SLIPS``.

    Run when first needed, after the answer is found wrong (``fn`` is then called under the forces ``also``).
    """
    others = [(f, _as_state(fn(s.copy(), f))[0]) for f in also]
    yield from _whole_step_slips(s, got, want)
    yield from _position_slips(s, got, want)
    clipped = float(np.clip(force, -1.0, 1.0))
    for slip, text in SLIPS:
        if all(g is not None and _close(g, _slipped_step(s, f, **slip)) for f, g in others):
            yield text.format(force=force, clipped=clipped), _slipped_step(s, force, **slip)


def _whole_step_slips(s: np.ndarray, got: np.ndarray, want: np.ndarray) -> Iterator[tuple[str, np.ndarray]]:
    """Slips that change the whole step: the derivative returned, no TAU, the state's order, another time step."""
    deriv = (want - s) / TAU
    yield ("you returned the derivative [x_dot, x_acc, theta_dot, theta_acc]: the next state is state + TAU * "
           "derivative"), deriv
    yield "the step is missing TAU: x' = x + TAU x_dot, x_dot' = x_dot + TAU x_acc, and so on", s + deriv
    yield "the state's order is [x, x_dot, theta, theta_dot], not [x, theta, x_dot, theta_dot]", want[[0, 2, 1, 3]]
    step, d = got - s, want - s
    if np.any(d[[0, 2]] != 0) and np.any(d[[1, 3]] != 0):  # positions and velocities both move
        k = float(step @ d / (d @ d))
        if abs(k - 1.0) > 1e-3 and k > 0:
            yield f"the step is {k:.3g} times as long as it should be: the time step is TAU = 0.02 s", s + k * d


def _position_slips(s: np.ndarray, got: np.ndarray, want: np.ndarray) -> Iterator[tuple[str, np.ndarray]]:
    """A position moved with the new velocity (semi-implicit Euler): explicit Euler moves it with the old one.

    The slip's output is the answer with that velocity right and the position moved by it, the rest as it is.
    """
    for i, name in ((0, "x"), (2, "theta")):
        if np.isclose(got[i], want[i], atol=ATOL, rtol=RTOL):
            continue
        vel = NAMES[i + 1]
        semi = got.copy()
        semi[i], semi[i + 1] = s[i] + TAU * got[i + 1], want[i + 1]
        yield (f"{name} moved with the NEW {vel} (semi-implicit Euler): explicit Euler uses the old one, "
               f"{name}' = {name} + TAU {vel} with the {vel} you were given"), semi


def _wrong_part(got: np.ndarray, want: np.ndarray, where: str) -> str:
    """The positions (explicit Euler) if they are wrong, else the velocities (the accelerations), with numbers."""
    if not _close(got[[0, 2]], want[[0, 2]]):
        return (f"x' and theta' are wrong {where}: explicit Euler gives x' = x + tau x_dot, "
                "theta' = theta + tau theta_dot")
    bad = [NAMES[i] for i in (1, 3) if not np.isclose(got[i], want[i], atol=ATOL, rtol=RTOL)]
    return (
        f"{' and '.join(bad)} wrong {where}: got {_fmt(got, 9)}, expected {_fmt(want, 9)}; check the accelerations "
        "(temp, theta_acc, x_acc) against the equations"
    )


def case_rest_stays_at_rest(fn: Callable[..., object]) -> str | None:
    """Upright, still, no force: nothing moves."""
    return _check_step(fn, [0.0, 0.0, 0.0, 0.0], 0.0, "at rest with F = 0 (nothing should move)")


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
    return _check_step(fn, [0.1, 0.5, 0.0, -0.3], 0.3, "from s = [0.1, 0.5, 0.0, -0.3] with F = 0.3 N")


def case_force_on_upright_pole(fn: Callable[..., object]) -> str | None:
    """Pole upright and still: only F acts (sin 0 = 0, cos 0 = 1)."""
    return _check_step(fn, [0.0, 0.0, 0.0, 0.0], 0.5, "with the pole upright and still, F = 0.5 N (only F acts)")


def case_force_is_clipped(fn: Callable[..., object]) -> str | None:
    forces = (20.0, -3.0, -0.4)
    for force in forces:
        hint = _check_step(fn, [0.0, 0.2, 0.0, 0.0], force, f"with a requested force of {force:g} N",
                           also=tuple(f for f in forces if f != force))
        if hint:
            return hint
    return None


def case_gravity_on_tilted_pole(fn: Callable[..., object]) -> str | None:
    """No force, pole tilted and still: only gravity acts."""
    return _check_step(fn, [0.0, 0.0, 0.1, 0.0], 0.0,
                       "with the pole tilted to 0.1 rad and no force (only gravity acts)")


def case_turning_pole(fn: Callable[..., object]) -> str | None:
    """A fast-turning, tilted pole: the m_p l theta_dot^2 sin(theta) term matters."""
    return _check_step(fn, [0.2, -0.4, -0.15, 2.0], 0.0, "with the pole turning (theta_dot = 2 rad/s)")


def case_random_states(fn: Callable[..., object]) -> str | None:
    rng = np.random.default_rng(2023)
    for _ in range(5):
        state = [float(v) for v in rng.uniform([-2, -2, -0.2, -2], [2, 2, 0.2, 2])]
        force = float(rng.uniform(-2.0, 2.0))
        hint = _check_step(fn, state, force, f"from s = {_fmt(np.array(state))} with F = {force:.4g} N")
        if hint:
            return hint
    return None


def case_steps_in_a_row(fn: Callable[..., object]) -> str | None:
    """The notebook replays an episode: each result goes back into euler_step as the next state."""
    want = np.array([0.0, 0.1, 0.05, -0.2])
    raw: object = want.copy()
    for k in range(3):
        want = reference_euler_step(want, 0.7)
        try:
            raw = fn(raw, 0.7)  # its own result, as it is, like the notebook's replay
        except NotImplementedError:
            raise
        except Exception as exc:  # noqa: BLE001 - only the second call on can fail here
            if k == 0:
                raise
            return (f"given its own result of the step before (a {type(raw).__name__}), as the notebook's replay "
                    f"does, euler_step raised {type(exc).__name__}: {exc}; return a numpy array of shape (4,)")
        got, hint = _as_state(raw)
        if hint:
            return f"{hint} (when given its own result of the step before, as the notebook's replay does)"
        assert got is not None
        if not _close(got, want):
            return (f"after {k + 1} steps in a row, each from your previous result, got {_fmt(got, 9)}, expected "
                    f"{_fmt(want, 9)}")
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
    case_steps_in_a_row,
]
