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
Every hint is a ``Hint`` in three steps: the symptom in words (what the answer does
wrong, the idea of the notebook to revisit), where (which term, with the numbers
the case computed), then the fix (the formula). A test keeps ``_slipped_step`` without slips equal to the env's step.

The notebook feeds each result back into ``euler_step`` (it replays an episode),
so one case does that too.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from helpers.checks import Case, Hint, as_array
from helpers.checks.diagnose import Form, diagnose, form_hint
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
_TEMP = "temp = (F + M_POLE L theta_dot^2 sin(theta)) / (M_CART + M_POLE)"
_THETA_ACC = f"theta_acc = (G sin(theta) - cos(theta) temp) / (L (4/3 - M_POLE cos^2(theta) / {_MASSES}))"
_X_ACC = f"x_acc = temp - M_POLE L theta_acc cos(theta) / {_MASSES}"
_CLIP = "clip first, f = min(max(force, -1), 1) (or float(np.clip(force, -1, 1)))"
_FORCE_AT = "the force that goes into temp: a request of {force:g} N must act as {clipped:g} N"
SLIPS: list[tuple[dict[str, Any], Hint]] = [
    ({"clip": "none"}, Hint("the force acts as requested, even beyond the course's bound of 1 N either way: revisit "
                            "the clip in the key equation", f"{_FORCE_AT}; the force was not clipped", _CLIP)),
    ({"clip": "clip10"}, Hint("the force is bounded at ten newtons: the course's env lets through one newton at most "
                              "either way, and its unused force magnitude plays no part",
                              f"{_FORCE_AT}; the force was clipped to +-10 N", _CLIP)),
    ({"clip": "upper"}, Hint("large pushes towards plus x are bounded, large pushes towards minus x are not: the "
                             "course's bound works both ways",
                             f"{_FORCE_AT}; the force was clipped only from above", _CLIP)),
    ({"clip": "lower"}, Hint("large pushes towards minus x are bounded, large pushes towards plus x are not: the "
                             "course's bound works both ways",
                             f"{_FORCE_AT}; the force was clipped only from below", _CLIP)),
    ({"clip": "zero_one"}, Hint("pushes towards minus x are lost: a negative force is a push to the left, and the "
                                "bound keeps it, up to one newton", f"{_FORCE_AT}; the force was clipped to [0, 1] N",
                                _CLIP)),
    ({"clip": "abs"}, Hint("the force lost its direction: a negative force pushes the cart towards minus x, and the "
                           "clip keeps its sign", f"{_FORCE_AT}; the force lost its sign (abs)",
                           "clip without abs: f = min(max(force, -1), 1)")),
    ({"clip": "sign"}, Hint("every force acts as a full push of one newton: the clip changes only requests beyond the "
                            "bound, smaller ones act as they are",
                            f"{_FORCE_AT}; you applied the force's sign (+-1 N) instead of the force",
                            "f = min(max(force, -1), 1), not np.sign(force)")),
    ({"clip": "minus"}, Hint("the force pushes the cart the wrong way: revisit which way a positive action pushes "
                             "(section 1)", "the force in temp has the wrong sign: a positive F pushes the cart "
                             "towards +x", f"{_TEMP}, with F the clipped force, not -F")),
    ({"gravity": -GRAVITY}, Hint("gravity lifts a tilted pole back up instead of pulling it further over",
                                 "theta_acc's numerator: gravity has the wrong sign",
                                 f"{_THETA_ACC}, with G = 9.8 (positive)")),
    ({"gravity": 0.0}, Hint("a tilted pole with no force stays where it is: gravity, which pulls it over, is "
                            "missing", "theta_acc's numerator: gravity is missing", _THETA_ACC)),
    ({"gravity": 9.81}, Hint("your numbers match another value of gravity than the course's: use the env's own "
                             "constants", "gravity: your numbers match g = 9.81",
                             "use the constant G (9.8 m/s^2) that the notebook read from the env")),
    ({"gravity": 10.0}, Hint("your numbers match a rounded value of gravity: use the env's own constants",
                             "gravity: your numbers match g = 10",
                             "use the constant G (9.8 m/s^2) that the notebook read from the env")),
    ({"length": 2 * HALF_LENGTH}, Hint("the pole acts twice as long as it is: the course's length constant is half "
                                       "the pole's length", "l is HALF the pole's length, L = 0.5 m (you used 1.0 m), "
                                       "in every term", "use L wherever the equations have l")),
    ({"spin": False}, Hint("a turning pole does not pull on the cart: the term of the spinning pole, which grows with "
                           "the square of its angular velocity, is missing",
                           "temp: the m_p l theta_dot^2 sin(theta) term is missing from temp", _TEMP)),
    ({"spin_mass": "cart"}, Hint("the spinning pole's term weighs the cart: it is the pole that spins",
                                 "the spin term uses the pole's mass, not M_CART (in temp)",
                                 "M_POLE * L * theta_dot**2 * sin(theta)")),
    ({"spin_mass": "total"}, Hint("the spinning pole's term weighs cart and pole together: only the pole spins",
                                  "the spin term uses the pole's mass, not the total mass (in temp)",
                                  "M_POLE * L * theta_dot**2 * sin(theta)")),
    ({"temp_mass": "cart"}, Hint("the push accelerates the cart as if the pole weighed nothing: it moves cart and pole "
                                 "together", f"temp divides by the total mass {_MASSES}, not by M_CART alone", _TEMP)),
    ({"temp_mass": "pole"}, Hint("the push is shared by the wrong mass: it moves cart and pole together",
                                 f"temp divides by the total mass {_MASSES}, not by M_POLE alone", _TEMP)),
    ({"denom": "cart"}, Hint("the denominator of the pole's angular acceleration weighs the cart where the pole goes",
                             "the pole's mass goes in theta_acc's denominator (you used M_CART)", _THETA_ACC)),
    ({"denom": "no_cos2"}, Hint("the denominator of the pole's angular acceleration does not change as the pole tilts: "
                                "it depends on the angle", "theta_acc's denominator: the cos^2(theta) is missing",
                                _THETA_ACC)),
    ({"denom": "no_total"}, Hint("the denominator of the pole's angular acceleration takes the pole's whole mass: it "
                                 "takes the pole's share of the total mass",
                                 "theta_acc's denominator: M_POLE cos^2(theta) is not divided by the total mass",
                                 _THETA_ACC)),
    ({"denom": "plus"}, Hint("the denominator of the pole's angular acceleration adds the pole's share where it takes "
                             "it away", f"theta_acc's denominator is L (4/3 MINUS M_POLE cos^2(theta) / {_MASSES})",
                             _THETA_ACC)),
    ({"denom": "brackets"}, Hint("the denominator of the pole's angular acceleration is grouped wrongly: the half "
                                 "length multiplies the whole bracket",
                                 "brackets in theta_acc's denominator: you wrote L * 4 / 3 - ...",
                                 "L * (4 / 3 - M_POLE * cos**2 / (M_CART + M_POLE))")),
    ({"x_acc": "before_theta_acc"}, Hint("the cart's acceleration ignores the pole's swing: the cart's equation needs "
                                         "the pole's angular acceleration, so the order of the computations matters",
                                         "x_acc: yours equals temp, as if theta_acc were 0",
                                         f"compute theta_acc first, then {_X_ACC}")),
    ({"x_acc": "cart"}, Hint("the pole's reaction on the cart is shared by the cart alone: it moves cart and pole "
                             "together", f"x_acc's second term divides by the total mass {_MASSES}, not by M_CART",
                             _X_ACC)),
    ({"x_acc": "cart_mass"}, Hint("the pole's reaction on the cart weighs the cart: it is the pole's",
                                  "x_acc's second term has the pole's mass, not M_CART", _X_ACC)),
    ({"x_acc": "plus"}, Hint("the pole's reaction on the cart points the wrong way",
                             "x_acc: the sign of its second term is wrong", _X_ACC)),
    ({"x_acc": "no_cos"}, Hint("the pole's reaction on the cart does not depend on its angle: it does",
                               "x_acc: the cos(theta) is missing", _X_ACC)),
    ({"moved": True}, Hint("the accelerations come from the pole after the step: explicit Euler takes them at the "
                           "state you were given", "sin(theta) and cos(theta): yours used theta + tau theta_dot, the "
                           "new angle; the accelerations must come from the state you were given",
                           "compute sin and cos of the given theta before moving theta")),
    ({"angle": "deg"}, Hint("the angle is converted as if it were in degrees: the state holds it in radians already",
                            "sin and cos: theta is already in radians (no conversion from degrees)",
                            "np.sin(theta), not np.sin(np.deg2rad(theta))")),
    ({"angle": "to_deg"}, Hint("the angle is converted to degrees: sine and cosine take radians, as the state holds "
                               "them", "sin and cos: do not convert theta to degrees",
                               "np.sin(theta) and np.cos(theta) as they are")),
    ({"swap_trig": True}, Hint("sine and cosine are swapped: gravity has no sideways pull on an upright pole",
                               "sin and cos are swapped: the upright pole (theta = 0) has sin = 0, cos = 1",
                               "sin(theta) goes with G and the spin term, cos(theta) with temp")),
]


EULER_FORM = Form(
    "euler_step", ("array", "list", "tensor"), result="the next state, four numbers",
    why="the notebook replays an episode, each next state going back into euler_step as the state",
    shape="the next state is four numbers in one flat array, in the order of the observation", args=("state", "force"),
    unchanged=("state",), formula=f"{_TEMP}; {_THETA_ACC}; {_X_ACC}; then x' = x + TAU x_dot, "
    "x_dot' = x_dot + TAU x_acc, theta' = theta + TAU theta_dot, theta_dot' = theta_dot + TAU theta_acc")
"""What euler_step must return (any flat container of four numbers: the replay indexes it and feeds it back), and
that it leaves the state it was given as it was."""


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.allclose(a, b, atol=ATOL, rtol=RTOL))


def _fmt(v: np.ndarray, digits: int = 6) -> str:
    return "[" + ", ".join(f"{x:.{digits}g}" for x in np.asarray(v).reshape(-1)) + "]"


def _filled(hint: Hint, **values: float) -> Hint:
    """``hint`` with the case's numbers (``{force}``, ``{clipped}``) written into its steps."""
    return Hint(*(level.format(**values) for level in hint.levels))


def _check_step(fn: Callable[..., object], state: list[float], force: float, where: str,
                also: tuple[float, ...] = ()) -> str | Hint | None:
    """None if ``fn(state, force)`` is the env's next state, else the most specific hint.

    A slip of ``SLIPS`` is named only if it also explains the answers from ``state`` under the forces ``also``.
    """
    s = np.array(state, dtype=np.float64)
    raw, changed = EULER_FORM.call(fn, s, force)
    want = reference_euler_step(s, force)
    got = np.asarray(as_array(raw) if form_hint(EULER_FORM, raw, (4,), changed) is None else want)

    def nonfinite(arr: np.ndarray) -> Hint:
        return Hint("euler_step returned a value that is not a finite number",
                    f"euler_step returned NaN or infinity {where}: got {_fmt(arr)}",
                    "look for a division by zero or a value never set; every term is finite for a finite state")

    return diagnose(raw, want, _step_slips(fn, s, force, got, want, also), "euler_step", atol=ATOL, rtol=RTOL,
                    form=EULER_FORM, changed=changed, nonfinite=nonfinite,
                    otherwise=lambda arr: _wrong_part(arr, want, where))


def _step_slips(fn: Callable[..., object], s: np.ndarray, force: float, got: np.ndarray, want: np.ndarray,
           also: tuple[float, ...]) -> Iterator[tuple[Hint, np.ndarray]]:
    """The slips, each with the next state it gives from ``s``: of the whole step, of the positions, then ``SLIPS``.

    Run when first needed, after the answer is found wrong (``fn`` is then called under the forces ``also``).
    """
    others = [(f, _state_or_none(fn(s.copy(), f))) for f in also]
    yield from _whole_step_slips(s, got, want)
    yield from _position_slips(s, got, want)
    clipped = float(np.clip(force, -1.0, 1.0))
    for slip, hint in SLIPS:
        if all(g is not None and _close(g, _slipped_step(s, f, **slip)) for f, g in others):
            yield _filled(hint, force=force, clipped=clipped), _slipped_step(s, force, **slip)


def _state_or_none(raw: object) -> np.ndarray | None:
    """``raw`` as a float array if it has ``EULER_FORM``, else None (it then explains no slip)."""
    return None if form_hint(EULER_FORM, raw, (4,)) else as_array(raw)


def _whole_step_slips(s: np.ndarray, got: np.ndarray, want: np.ndarray) -> Iterator[tuple[Hint, np.ndarray]]:
    """Slips that change the whole step: the derivative returned, no TAU, the state's order, another time step."""
    deriv = (want - s) / TAU
    yield Hint("the answer is the rate of change of the state, not the state one time step later",
               "you returned the derivative [x_dot, x_acc, theta_dot, theta_acc]",
               "the next state is state + TAU * derivative"), deriv
    yield Hint("the state moves as if a whole second passed: the time step is missing",
               "the step is missing TAU: every change is TAU times its rate",
               "x' = x + TAU x_dot, x_dot' = x_dot + TAU x_acc, and so on"), s + deriv
    yield Hint("the four numbers come back in another order than the observation's (section 1's table)",
               "the order of the four numbers returned: yours are x, theta, x_dot, theta_dot",
               "return np.array([x', x_dot', theta', theta_dot'])"), want[[0, 2, 1, 3]]
    step, d = got - s, want - s
    if np.any(d[[0, 2]] != 0) and np.any(d[[1, 3]] != 0):  # positions and velocities both move
        k = float(step @ d / (d @ d))
        if abs(k - 1.0) > 1e-3 and k > 0:
            yield Hint("the step is too long or too short: revisit the simulator's time step",
                       f"the step is {k:.3g} times as long as it should be",
                       "the time step is TAU = 0.02 s, the constant read from the env"), s + k * d


def _position_slips(s: np.ndarray, got: np.ndarray, want: np.ndarray) -> Iterator[tuple[Hint, np.ndarray]]:
    """A position moved with the new velocity (semi-implicit Euler): explicit Euler moves it with the old one.

    The slip's output is the answer with that velocity right and the position moved by it, the rest as it is.
    """
    for i, name in ((0, "x"), (2, "theta")):
        if np.isclose(got[i], want[i], atol=ATOL, rtol=RTOL):
            continue
        vel = NAMES[i + 1]
        semi = got.copy()
        semi[i], semi[i + 1] = s[i] + TAU * got[i + 1], want[i + 1]
        yield Hint("a position moved with the velocity after the step (semi-implicit Euler): explicit Euler moves "
                   "every position with the velocity of the state you were given",
                   f"{name} moved with the NEW {vel} (semi-implicit Euler)",
                   f"{name}' = {name} + TAU {vel}, with the {vel} you were given"), semi


def _wrong_part(got: np.ndarray, want: np.ndarray, where: str) -> Hint:
    """The positions (explicit Euler) if they are wrong, else the velocities (the accelerations), with numbers."""
    if not _close(got[[0, 2]], want[[0, 2]]):
        return Hint("the positions after the step are wrong: revisit how explicit Euler moves a position",
                    f"x' and theta' are wrong {where}: got {_fmt(got, 9)}, expected {_fmt(want, 9)}",
                    "x' = x + TAU x_dot, theta' = theta + TAU theta_dot, with the velocities you were given")
    bad = [NAMES[i] for i in (1, 3) if not np.isclose(got[i], want[i], atol=ATOL, rtol=RTOL)]
    return Hint(
        "the velocities after the step are wrong, so the accelerations are: compare them with the equations of "
        "motion term by term",
        f"{' and '.join(bad)} wrong {where}: got {_fmt(got, 9)}, expected {_fmt(want, 9)}; check the accelerations "
        "(temp, theta_acc, x_acc) against the equations",
        f"{_TEMP}; {_THETA_ACC}; {_X_ACC}; then x_dot' = x_dot + TAU x_acc, theta_dot' = theta_dot + TAU theta_acc",
    )


def case_rest_stays_at_rest(fn: Callable[..., object]) -> str | Hint | None:
    """Upright, still, no force: nothing moves."""
    return _check_step(fn, [0.0, 0.0, 0.0, 0.0], 0.0, "at rest with F = 0 (nothing should move)")


def case_input_not_changed(fn: Callable[..., object]) -> str | Hint | None:
    """The state passed in must not be modified in place (``EULER_FORM.unchanged``); the values come later."""
    _, changed = EULER_FORM.call(fn, np.array([0.1, 0.5, 0.02, -0.3]), 0.3)
    return form_hint(EULER_FORM, None, None, changed) if changed else None


def case_positions_use_old_velocities(fn: Callable[..., object]) -> str | Hint | None:
    """Pole upright but turning, cart moving: the positions move by tau times the velocities."""
    return _check_step(fn, [0.1, 0.5, 0.0, -0.3], 0.3, "from s = [0.1, 0.5, 0.0, -0.3] with F = 0.3 N")


def case_force_on_upright_pole(fn: Callable[..., object]) -> str | Hint | None:
    """Pole upright and still: only F acts (sin 0 = 0, cos 0 = 1)."""
    return _check_step(fn, [0.0, 0.0, 0.0, 0.0], 0.5, "with the pole upright and still, F = 0.5 N (only F acts)")


def case_force_is_clipped(fn: Callable[..., object]) -> str | Hint | None:
    forces = (20.0, -3.0, -0.4)
    for force in forces:
        hint = _check_step(fn, [0.0, 0.2, 0.0, 0.0], force, f"with a requested force of {force:g} N",
                           also=tuple(f for f in forces if f != force))
        if hint:
            return hint
    return None


def case_gravity_on_tilted_pole(fn: Callable[..., object]) -> str | Hint | None:
    """No force, pole tilted and still: only gravity acts."""
    return _check_step(fn, [0.0, 0.0, 0.1, 0.0], 0.0,
                       "with the pole tilted to 0.1 rad and no force (only gravity acts)")


def case_turning_pole(fn: Callable[..., object]) -> str | Hint | None:
    """A fast-turning, tilted pole: the m_p l theta_dot^2 sin(theta) term matters."""
    return _check_step(fn, [0.2, -0.4, -0.15, 2.0], 0.0, "with the pole turning (theta_dot = 2 rad/s)")


def case_random_states(fn: Callable[..., object]) -> str | Hint | None:
    rng = np.random.default_rng(2023)
    for _ in range(5):
        state = [float(v) for v in rng.uniform([-2, -2, -0.2, -2], [2, 2, 0.2, 2])]
        force = float(rng.uniform(-2.0, 2.0))
        hint = _check_step(fn, state, force, f"from s = {_fmt(np.array(state))} with F = {force:.4g} N")
        if hint:
            return hint
    return None


def case_steps_in_a_row(fn: Callable[..., object]) -> str | Hint | None:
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
            return Hint("euler_step fails when it is given its own result, as the notebook's replay does: an "
                        "episode is many steps, each from the one before",
                        f"given its own result of the step before (a {type(raw).__name__}), euler_step raised "
                        f"{type(exc).__name__}: {exc}",
                        "return a numpy array of shape (4,), and accept one as the state")
        hint = form_hint(EULER_FORM, raw, (4,))
        if hint:
            return Hint(hint.symptom, f"{hint.where} (when given its own result of the step before, as the "
                        "notebook's replay does)", hint.fix)
        got = np.asarray(as_array(raw))
        if not _close(got, want):
            return Hint("one step is right, several steps in a row are not: each result must carry over, as it is, "
                        "as the next state",
                        f"after {k + 1} steps in a row, each from your previous result, got {_fmt(got, 9)}, "
                        f"expected {_fmt(want, 9)}",
                        "return a new array each time, leave the input unchanged, keep nothing between calls")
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
