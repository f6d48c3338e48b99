"""A tool of decision 0046 (docs/decisions/0046-cstr-pi-simc.md), no document: the step test behind the CSTR task's PI.

On pc-gym's CSTR at the task's step (0.25 min), raw units, no RL: the steady states over the coolant's range, a
+1 K step of the coolant from its steady state at 301 K, the first-order-plus-dead-time model that Smith's two-point
method reads off it (τ = 1.5·(t63 − t28), θ = t63 − τ), the PI by Skogestad's SIMC rule (τc = θ:
Kc = τ / (K·(τc + θ)), τI = min(τ, 4·(τc + θ))), and the hottest the reactor gets at the hottest input from the
corners of the task's starts. Needs the extra: pip install 'shadowrl[cstr]'.
Usage: python scripts/cstr_step_test.py
"""

from __future__ import annotations

import warnings

import numpy as np

warnings.filterwarnings("ignore")
DT, STEPS = 0.25, 400


def plant(x0: list[float]):
    from pcgym import make_env

    params = {
        "N": STEPS,
        "tsim": DT * STEPS,
        "SP": {"Ca": [0.85] * STEPS},
        "o_space": {"low": np.array([0.7, 300, 0.8]), "high": np.array([1, 350, 0.9])},
        "a_space": {"low": np.array([295]), "high": np.array([302])},
        "x0": np.array(x0),
        "model": "cstr",
        "normalise_o": False,
        "normalise_a": False,
        "integration_method": "casadi",
    }
    env = make_env(params)
    env.reset()
    return env


def hold(tc: float, x0: tuple[float, float] = (0.8, 330.0)) -> np.ndarray:
    """``[Ca, T]`` after each step with the coolant held at ``tc`` (K)."""
    env = plant([x0[0], x0[1], 0.85])
    return np.array([env.step(np.array([tc]))[0][:2].copy() for _ in range(STEPS - 1)])


def main() -> None:
    for tc in (295.0, 298.0, 301.0, 302.0):
        ca, t = hold(tc)[-1]
        print(f"steady state at Tc = {tc:.0f} K: Ca = {ca:.4f} mol/L, T = {t:.2f} K")
    ca_ss, t_ss = hold(301.0)[-1]
    step = hold(302.0, (ca_ss, t_ss))[:, 0] - ca_ss
    gain = step[-1] / 1.0
    t63 = (int(np.argmax(np.abs(step) >= 0.632 * abs(step[-1]))) + 1) * DT
    t28 = (int(np.argmax(np.abs(step) >= 0.283 * abs(step[-1]))) + 1) * DT
    tau = 1.5 * (t63 - t28)
    theta = t63 - tau
    tau_c = theta
    kc = tau / (gain * (tau_c + theta))
    tau_i = min(tau, 4 * (tau_c + theta))
    print(f"step 301 -> 302 K: K = {gain:.5f} mol/L per K, t28 = {t28:.2f} min, t63 = {t63:.2f} min, tau = {tau:.3f} min, theta = {theta:.3f} min")
    print(f"SIMC PI (tau_c = theta): Kc = {kc:.1f} K per mol/L, tau_I = {tau_i:.3f} min")
    hottest = max(hold(302.0, (ca0, t0))[:, 1].max() for ca0 in (0.75, 0.85) for t0 in (320.0, 330.0))
    print(f"hottest T at Tc = 302 K from the corners of the task's starts: {hottest:.2f} K")


if __name__ == "__main__":
    main()
