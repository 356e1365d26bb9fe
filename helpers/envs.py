"""The continuous-action CartPole of the course, as a Gymnasium environment.

The dynamics are the classic cart-pole of Barto, Sutton & Anderson (1983) with
the corrected equations of Florian (2007), integrated with explicit Euler:

    temp     = (F + m_p l thetadot^2 sin(theta)) / (m_c + m_p)
    thetaacc = (g sin(theta) - cos(theta) temp) / (l (4/3 - m_p cos^2(theta) / (m_c + m_p)))
    xacc     = temp - m_p l thetaacc cos(theta) / (m_c + m_p)
    x'  = x + tau xdot,          xdot'     = xdot + tau xacc
    th' = theta + tau thetadot,  thetadot' = thetadot + tau thetaacc

The action is one real number, the force F in newtons. The course's env declares
``Box(-1, 1)`` and *silently* clips the action to [-1, 1] N. Here the bound is
explicit: ``force_bound`` chooses it (``None`` for none), ``on_out_of_bound``
chooses between clipping (the course's behaviour) and raising, and ``info``
reports both the requested and the applied force on every step.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

ENV_ID = "ContinuousCartPole-v0"
MAX_EPISODE_STEPS = 500


class ContinuousCartPoleEnv(gym.Env[np.ndarray, np.ndarray]):
    """CartPole with one continuous action, the force on the cart (newtons).

    Observation (float64): ``[x, x_dot, theta, theta_dot]`` in m, m/s, rad, rad/s.
    Reward: 1.0 on every step, the failing step included.
    Terminated: ``|x| > 2.4`` or ``|theta| > 12 deg``; truncation at 500 steps is
    added by the registration (``max_episode_steps``), as a time limit.

    Args:
        force_bound: the largest force magnitude applied, in newtons (the course:
            1.0). ``None`` applies any finite force.
        on_out_of_bound: ``"clip"`` clips the requested force to the bound (the
            course's behaviour, made visible in ``info``); ``"raise"`` raises a
            ``ValueError`` for a force outside the bound.
        render_mode: ``None`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    # The course's constants (COURSE_FACTS.md), SI units.
    gravity = 9.8
    masscart = 1.0
    masspole = 0.1
    total_mass = masscart + masspole
    length = 0.5  # half the pole's length
    polemass_length = masspole * length
    tau = 0.02  # seconds between state updates
    x_threshold = 2.4
    theta_threshold_radians = 12 * 2 * math.pi / 360

    def __init__(
        self,
        force_bound: float | None = 1.0,
        on_out_of_bound: Literal["clip", "raise"] = "clip",
        render_mode: str | None = None,
    ) -> None:
        if force_bound is not None and not (math.isfinite(force_bound) and force_bound > 0):
            raise ValueError(f"force_bound must be a positive finite number or None, got {force_bound!r}")
        if on_out_of_bound not in ("clip", "raise"):
            raise ValueError(f"on_out_of_bound must be 'clip' or 'raise', got {on_out_of_bound!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.force_bound = force_bound
        self.on_out_of_bound = on_out_of_bound
        self.render_mode = render_mode

        bound = np.inf if force_bound is None else force_bound
        self.action_space = spaces.Box(-bound, bound, shape=(1,), dtype=np.float32)
        high = np.array(
            [self.x_threshold * 2, np.inf, self.theta_threshold_radians * 2, np.inf],
            dtype=np.float64,
        )
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.state: tuple[float, float, float, float] | None = None
        self._fallen = False

    # ------------------------------------------------------------------ action
    def _requested_force(self, action: Any) -> float:
        """The action as one float, or a ValueError that says what is wrong."""
        if isinstance(action, np.ndarray):
            if action.shape != (1,) and action.shape != ():
                raise ValueError(
                    f"action must have shape (1,) (one force in newtons), got shape {action.shape}"
                    + (" - did you pass a batch? take action[0]" if action.size == 1 else "")
                )
            force = float(action.item())  # the one element as a Python float, as float(action.reshape(())) gives it
        elif isinstance(action, (float, int, np.floating, np.integer)) and not isinstance(action, bool):
            force = float(action)
        else:
            arr = np.asarray(action, dtype=np.float64)  # lists, tensors, ...
            if arr.shape != (1,) and arr.shape != ():
                raise ValueError(f"action must have shape (1,) (one force in newtons), got shape {arr.shape}")
            force = float(arr.reshape(()))
        if not math.isfinite(force):
            raise ValueError(f"action must be a finite force in newtons, got {force} (NaN or infinite)")
        return force

    # -------------------------------------------------------------------- step
    @classmethod
    def dynamics(cls, x: Any, x_dot: Any, theta: Any, theta_dot: Any, force: Any, costheta: Any, sintheta: Any
                 ) -> tuple[Any, Any, Any, Any]:
        """One step of the cart-pole's equations of motion, explicit Euler: the next (x, x_dot, theta, theta_dot).

        Floats here; ``helpers.side_by_side`` passes arrays of many states, and the same operations in the same
        order give each the numbers this env gives it alone.
        """
        temp = (force + cls.polemass_length * theta_dot * theta_dot * sintheta) / cls.total_mass
        thetaacc = (cls.gravity * sintheta - costheta * temp) / (
            cls.length * (4.0 / 3.0 - cls.masspole * costheta * costheta / cls.total_mass)
        )
        xacc = temp - cls.polemass_length * thetaacc * costheta / cls.total_mass
        # positions move with the old velocities
        return (x + cls.tau * x_dot, x_dot + cls.tau * xacc, theta + cls.tau * theta_dot,
                theta_dot + cls.tau * thetaacc)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        if self._fallen:
            raise RuntimeError("the episode has terminated: call reset() before step()")
        requested = self._requested_force(action)
        force = requested
        bound = self.force_bound
        if bound is not None and (force > bound or force < -bound):
            if self.on_out_of_bound == "raise":
                raise ValueError(
                    f"force {requested:.4g} N is outside the bound [-{bound:g}, {bound:g}] N "
                    "(on_out_of_bound='raise')"
                )
            force = bound if force > 0 else -bound

        x, x_dot, theta, theta_dot = self.state
        x, x_dot, theta, theta_dot = self.dynamics(x, x_dot, theta, theta_dot, force, math.cos(theta), math.sin(theta))
        self.state = (x, x_dot, theta, theta_dot)

        terminated = (
            x < -self.x_threshold
            or x > self.x_threshold
            or theta < -self.theta_threshold_radians
            or theta > self.theta_threshold_radians
        )
        self._fallen = terminated
        info = {"force": force, "requested_force": requested, "clipped": force != requested}
        return np.array(self.state), 1.0, terminated, False, info

    # ------------------------------------------------------------------- reset
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start state uniform in [-0.05, 0.05]^4 (``options={"state": s}`` sets it)."""
        super().reset(seed=seed)
        if options is not None and "state" in options:
            s = np.asarray(options["state"], dtype=np.float64)
            if s.shape != (4,) or not np.all(np.isfinite(s)):
                raise ValueError(f"options['state'] must be 4 finite numbers, got {options['state']!r}")
        else:
            s = self.np_random.uniform(low=-0.05, high=0.05, size=(4,))
        self.state = (float(s[0]), float(s[1]), float(s[2]), float(s[3]))
        self._fallen = False
        return np.array(self.state), {}

    # ------------------------------------------------------------------ render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; use render_mode='rgb_array'")
            return None
        if self.state is None:
            raise RuntimeError("call reset() before render()")
        return draw_cartpole(self.state, self.x_threshold)


def draw_cartpole(
    state: tuple[float, float, float, float] | np.ndarray,
    x_threshold: float = 2.4,
    width: int = 600,
    height: int = 400,
) -> np.ndarray:
    """One RGB frame (height, width, 3) uint8 of the cart and pole, drawn with numpy."""
    x, _, theta, _ = (float(v) for v in state)
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    scale = width / (2 * x_threshold * 1.25)
    track_y = int(height * 0.7)
    img[track_y : track_y + 2, :, :] = 0
    # the failure limits
    for lim in (-x_threshold, x_threshold):
        lx = int(width / 2 + lim * scale)
        if 0 <= lx < width:
            img[track_y - 30 : track_y, max(lx - 1, 0) : lx + 1] = (200, 60, 60)
    cart_w, cart_h = 50, 30
    cx = int(width / 2 + x * scale)
    x0, x1 = max(cx - cart_w // 2, 0), min(cx + cart_w // 2, width)
    y0, y1 = track_y - cart_h, track_y
    if x0 < x1:
        img[y0:y1, x0:x1] = (30, 30, 30)
    # the pole: 2 * length in metres, drawn as a thick line of sampled points
    pole_len = scale * 2 * ContinuousCartPoleEnv.length
    t = np.linspace(0.0, 1.0, 200)
    px = cx + t * pole_len * math.sin(theta)
    py = y0 - t * pole_len * math.cos(theta)
    for dx in range(-4, 5):
        xs = np.clip((px + dx).astype(int), 0, width - 1)
        ys = np.clip(py.astype(int), 0, height - 1)
        img[ys, xs] = (202, 152, 101)
    return img


def make(**kwargs: Any) -> gym.Env:
    """``gymnasium.make(ENV_ID, **kwargs)``, registering the env first if needed."""
    register()
    return gym.make(ENV_ID, **kwargs)


def register() -> None:
    """Register ``ContinuousCartPole-v0`` with Gymnasium (idempotent).

    ``gymnasium.make`` then adds only the ``TimeLimit`` of 500 steps. Gymnasium's two other default layers would
    redo on every step what this env does itself: ``OrderEnforcing`` (the env raises on a step before ``reset``)
    and ``PassiveEnvChecker`` (the API checks; tests/test_envs.py runs Gymnasium's and SB3's full ``check_env``).
    """
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="helpers.envs:ContinuousCartPoleEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            order_enforce=False,
            disable_env_checker=True,
        )


register()
