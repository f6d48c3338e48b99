"""pc-gym's continuously stirred tank reactor (CSTR), its concentration held by a PI controller on the coolant
temperature: a process-control system with a textbook controller, run by nobody here (issue 49's confirmation system).

The env is pc-gym's own (``pcgym.make_env``, model ``cstr``: an exothermic reaction A → B, states the concentration
``Ca`` (mol/L) and the reactor temperature ``T`` (K), the input the coolant temperature ``Tc`` in [295, 302] K), with
the settings of pc-gym's quick start: 100 steps over 25 minutes (dt = 0.25 min), the setpoint ``Ca = 0.85`` for the
first half and ``0.9`` for the second, observations ``[Ca, T, Ca setpoint]`` and the action normalised to [-1, 1], and
its reward, minus the squared setpoint error per step. CasADi integrates it (1.2 ms a step here; JAX 10 ms).

What this package adds, nothing about the plant:

- **Starts** drawn from the episode seed (``self.np_random``): ``Ca₀`` uniform in [0.75, 0.85] and ``T₀`` in [320, 330]
  K (pc-gym's quick start starts every episode at 0.8 and 330, so a test set would be one start repeated).
- **No failure signal.** Held at 302 K, the hottest input, the reactor stays at or below 330.1 K from the corners of the
  starts here and settles at 328.7 K (``scripts/cstr_step_test.py``), below the 332 K of pc-gym's constraints guide, so
  that constraint would not fire; harm is read on the return alone, as on Mountain Car (``info["temperature"]`` is T).
- **The time limit as a truncation**: pc-gym ends its episode with ``terminated`` at its last step; it is a time
  limit, so the learner bootstraps through it.
- **The controller**, a PI on the concentration error tuned by Skogestad's SIMC rule from a step test, written down
  before any run (decision 0046 (docs/decisions/0046-cstr-pi-simc.md)); its error, integral and previous error ride in
  the observation (:class:`shadowrl.controllers.PIDObservation`), so it is a pure function of what the learner sees.

Metrics: no success signal (setpoint tracking has no goal) and no failure signal, so the evaluation reports the return.
pc-gym and its dependencies (casadi, jax, diffrax, do-mpc) are the optional extra ``shadowrl[cstr]``.
"""

from __future__ import annotations

import copy
from typing import Any, Mapping, Optional

import gymnasium as gym
import numpy as np

from shadowrl.controllers import PID, PIDObservation
from shadowrl.scenarios import SeededReset
from shadowrl.tasks.base import Task

STEPS, MINUTES = 100, 25.0
DT = MINUTES / STEPS
"""pc-gym's quick start: 100 steps over 25 minutes."""
TC_LOW, TC_HIGH = 295.0, 302.0
"""The coolant temperature's range (K), pc-gym's quick start."""
OBS_LOW, OBS_HIGH = np.array([0.7, 300.0, 0.8]), np.array([1.0, 350.0, 0.9])
"""The bounds pc-gym normalises ``[Ca, T, Ca setpoint]`` by (its quick start)."""
SETPOINTS = (0.85, 0.9)
START_CA, START_T = (0.75, 0.85), (320.0, 330.0)

KC, TAU_I = -25.9, 1.125
"""The PI's gain (K per mol/L of error) and integral time (min), by SIMC from the step test of decision 0046."""
BIAS_TC = 301.0
"""The PI's output at zero error and integral: the step test's operating point (K)."""
OPTIONS: dict[str, Any] = {"kc": KC, "tau_i": TAU_I}
"""The PI's gain and integral time (the defaults are decision 0046's SIMC tuning)."""


def _denormalise(obs: np.ndarray) -> np.ndarray:
    return OBS_LOW + (np.asarray(obs, dtype=np.float64)[..., :3] + 1.0) / 2.0 * (OBS_HIGH - OBS_LOW)


def concentration_error(obs: np.ndarray) -> float:
    """Setpoint minus concentration (mol/L), from pc-gym's normalised observation."""
    ca, _, setpoint = _denormalise(obs)
    return float(setpoint - ca)


class PcGymCSTR(gym.Env):
    """pc-gym's CSTR with seeded starts and the time limit as a truncation; ``info["temperature"]`` is ``T`` (K)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self) -> None:
        try:
            import pcgym
        except ImportError as exc:
            raise ImportError("task 'cstr' needs pc-gym: pip install 'shadowrl[cstr]' (pcgym, casadi, jax, diffrax, do-mpc)") from exc
        half = STEPS // 2
        self._params = {
            "N": STEPS,
            "tsim": MINUTES,
            "SP": {"Ca": [SETPOINTS[0]] * half + [SETPOINTS[1]] * (STEPS - half)},
            "o_space": {"low": OBS_LOW.copy(), "high": OBS_HIGH.copy()},
            "a_space": {"low": np.array([TC_LOW]), "high": np.array([TC_HIGH])},
            "x0": np.array([0.8, 330.0, SETPOINTS[0]]),
            "model": "cstr",
            "normalise_o": True,
            "normalise_a": True,
            "integration_method": "casadi",
        }
        self._env = pcgym.make_env(copy.deepcopy(self._params))
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        ca0, t0 = self.np_random.uniform(*START_CA), self.np_random.uniform(*START_T)
        self._env.env_params["x0"] = np.array([ca0, t0, SETPOINTS[0]])
        obs, _ = self._env.reset()
        return obs.astype(np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(1), -1.0, 1.0)
        obs, reward, done, _, _ = self._env.step(a)
        temperature = float(self._env.state[1])
        return obs.astype(np.float32), float(reward), False, bool(done), {"temperature": temperature}


def tc_to_action(tc: float) -> float:
    """A coolant temperature (K) as the env's normalised action."""
    return 2.0 * (tc - TC_LOW) / (TC_HIGH - TC_LOW) - 1.0


def coolant_pi(kc: float = KC, tau_i: float = TAU_I) -> PID:
    """The PI ``Tc = BIAS_TC + kc·(e + ∫e/τ_I)`` in the env's normalised action (the same law, scaled by 2/7 K⁻¹), on a
    :class:`PIDObservation` observation."""
    scale = 2.0 / (TC_HIGH - TC_LOW)
    return PID(kp=kc * scale, ki=kc / tau_i * scale, kd=0.0, dt=DT, bias=tc_to_action(BIAS_TC), low=-1.0, high=1.0)


def _check(options: Mapping[str, Any]) -> None:
    for name, sign in (("kc", -1), ("tau_i", 1)):
        value = options[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value * sign <= 0:
            raise ValueError(
                f"option {name!r} must be a finite number {'< 0 (direct acting: the plant gain is negative)' if sign < 0 else '> 0'}, got {value!r}"
            )


def make_env(options: Mapping[str, Any]) -> gym.Env:
    # anti-windup: the integral term alone stays within half the coolant's range either side of the bias
    limit = (TC_HIGH - TC_LOW) / 2.0 * options["tau_i"] / abs(options["kc"])
    return SeededReset(PIDObservation(PcGymCSTR(), concentration_error, DT, integral_limit=limit))


TASK = Task(
    name="cstr",
    description="pc-gym's CSTR with a SIMC-tuned PI on the coolant temperature (optional extra shadowrl[cstr])",
    defaults=OPTIONS,
    make_env=make_env,
    make_baseline=lambda options: coolant_pi(options["kc"], options["tau_i"]),
    check=_check,
    success=None,
    failure=None,
    metrics={"return_mean": "mean test return (minus the squared concentration error per step, pc-gym's reward)"},
)
