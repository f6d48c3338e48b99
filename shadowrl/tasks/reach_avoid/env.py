"""The 2-D reach-avoid task of the paper (Sec. 5.1): reach a goal, avoid one line-segment obstacle."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

SIZE = 10.0
GOAL_REWARD = 500.0
STEP_REWARD = -1.0
DISTANCE_WEIGHT = 2.0
COLLISION_PENALTY = 2.0
REWARD_TYPES = ("sparse", "dense")
OPTION_KEYS = ("agent", "goal", "obstacle")


def _orientation(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
    """Sign of the cross product (q - p) x (r - p): >0 left turn, <0 right turn, 0 collinear."""
    return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))


def _on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> bool:
    """For collinear p, q, r: does q lie on the closed segment p-r?"""
    return min(p[0], r[0]) <= q[0] <= max(p[0], r[0]) and min(p[1], r[1]) <= q[1] <= max(p[1], r[1])


def segments_intersect(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> bool:
    """True if the closed segments p1-p2 and q1-q2 share at least one point (touching counts)."""
    o1 = _orientation(p1, p2, q1)
    o2 = _orientation(p1, p2, q2)
    o3 = _orientation(q1, q2, p1)
    o4 = _orientation(q1, q2, p2)
    if ((o1 > 0 and o2 < 0) or (o1 < 0 and o2 > 0)) and ((o3 > 0 and o4 < 0) or (o3 < 0 and o4 > 0)):
        return True
    return (
        (o1 == 0 and _on_segment(p1, q1, p2))
        or (o2 == 0 and _on_segment(p1, q2, p2))
        or (o3 == 0 and _on_segment(q1, p1, q2))
        or (o4 == 0 and _on_segment(q1, p2, q2))
    )


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance from point p to the closed segment a-b."""
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _as_point(value: Any, name: str) -> np.ndarray:
    try:
        point = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"option {name!r} must be a pair of numbers (x, y), got {value!r}") from exc
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise ValueError(f"option {name!r} must be a finite pair (x, y), got {value!r}")
    if np.any(point < 0.0) or np.any(point > SIZE):
        raise ValueError(f"option {name!r} must lie in [0, {SIZE:g}]^2, got {tuple(point)}")
    return point


def _check_range(name: str, value: Sequence[float], low: float, high: float) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}") from exc
    if not (low <= lo <= hi <= high):
        raise ValueError(f"{name} must satisfy {low} <= low <= high <= {high}, got {value!r}")
    return lo, hi


class ReachAvoidEnv(gym.Env):
    """
    ## Description

    A point agent in the continuous square `[0, 10]^2` must reach a goal while an obstacle, a line
    segment, blocks the way in most scenarios. This is the demo task of *Reinforcement Learning in
    Shadow Mode* (Gassert & Althoff, Sec. 5.1). The go-to-goal baseline
    (:class:`shadowrl.controllers.GoToGoal`) is optimal without an obstacle and gets stuck behind
    one, which leaves room for an RL agent to improve on it.

    Obstacle placement is not given in the paper. By default the obstacle is placed *across* the
    straight start-to-goal line, so the baseline is blocked in a good share of scenarios: its centre
    lies at a random fraction `obstacle_position` of the way from start to goal, shifted sideways by
    up to `obstacle_shift` half-lengths, its length is drawn from `obstacle_length`, and it is
    rotated from the perpendicular of the start-goal line by up to `obstacle_angle` radians. The
    endpoints are clipped to the square, and scenarios where start or goal lie within
    `obstacle_clearance` of the obstacle are redrawn.

    ## Observation Space

    `Box(0, 10, (9,), float32)`:

    | Num | Observation                   | Min | Max |
    |-----|-------------------------------|-----|-----|
    | 0   | agent x                       | 0   | 10  |
    | 1   | agent y                       | 0   | 10  |
    | 2   | goal x                        | 0   | 10  |
    | 3   | goal y                        | 0   | 10  |
    | 4   | obstacle endpoint 1 x         | 0   | 10  |
    | 5   | obstacle endpoint 1 y         | 0   | 10  |
    | 6   | obstacle endpoint 2 x         | 0   | 10  |
    | 7   | obstacle endpoint 2 y         | 0   | 10  |
    | 8   | obstacle present (1) or not (0) | 0 | 1   |

    Without an obstacle, entries 4-7 are zero and entry 8 is 0. Zeros alone would be ambiguous
    (a degenerate segment at the origin is a valid, if tiny, obstacle), so the flag makes the two
    cases separable for a network and for controllers.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: the step in x and y. Actions are clipped to `[-1, 1]`; the new
    position is clipped to the square. NaN or infinite actions raise `ValueError`.

    ## Reward

    - `"sparse"`: `+500` on the step that reaches the goal, `-1` on every other step.
    - `"dense"`: `r_sparse + 2 * (d_{t-1} - d_t) - 2 * [collision]`, where `d` is the Euclidean
      distance to the goal.

    ## Starting State

    The agent starts uniformly in the left half (`x < 5`), the goal uniformly in the right half
    (`x > 5`). With probability `obstacle_prob` there is one obstacle, placed as described above.
    `reset(options=...)` can fix any part of a scenario exactly:
    `{"agent": (x, y), "goal": (x, y), "obstacle": ((x1, y1), (x2, y2)) or None}`; keys left out
    are drawn as usual. Fixed positions may lie anywhere in `[0, 10]^2`.

    ## Episode End

    - Termination: the agent is within `epsilon` of the goal (`||p - g|| <= epsilon`).
    - Truncation: 100 steps, set by the `TimeLimit` wrapper at registration
      (`gymnasium.make("shadowrl/ReachAvoid-v0")`).

    A step whose straight segment from the old to the new position touches or crosses the
    obstacle is a *collision*: the agent keeps its old position.

    ## Arguments

    - `epsilon` (float > 0, default 0.2): goal radius; the paper uses 0.02 and 0.2.
    - `reward` (`"sparse"` | `"dense"`, default `"sparse"`).
    - `obstacle_prob` (float in [0, 1], default 0.95): share of scenarios with an obstacle.
    - `obstacle_length` ((low, high), default (1, 3)): obstacle length range.
    - `obstacle_position` ((low, high) in [0, 1], default (0.3, 0.7)): where along the
      start-goal line the obstacle's centre lies.
    - `obstacle_shift` (float >= 0, default 1.5): sideways shift of the centre, in half-lengths;
      below 1 the (unclipped) obstacle always crosses the straight start-goal line.
    - `obstacle_angle` (float in [0, pi/2], default pi/6): largest rotation from perpendicular.
    - `obstacle_clearance` (float >= 0, default 0.5): least distance of start and goal from it.
    - `render_mode` (`None` | `"rgb_array"`).

    ## Info

    `is_goal_reached` (bool), `collision` (bool), `distance` (float), `is_success` (same as
    `is_goal_reached`, for SB3's success-rate logging).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        epsilon: float = 0.2,
        reward: str = "sparse",
        obstacle_prob: float = 0.95,
        obstacle_length: Sequence[float] = (1.0, 3.0),
        obstacle_position: Sequence[float] = (0.3, 0.7),
        obstacle_shift: float = 1.5,
        obstacle_angle: float = np.pi / 6,
        obstacle_clearance: float = 0.5,
        render_mode: Optional[str] = None,
    ) -> None:
        if not (isinstance(epsilon, (int, float)) and np.isfinite(epsilon) and epsilon > 0):
            raise ValueError(f"epsilon must be a finite number > 0, got {epsilon!r}")
        if reward not in REWARD_TYPES:
            raise ValueError(f"reward must be one of {REWARD_TYPES}, got {reward!r}")
        if not (0.0 <= float(obstacle_prob) <= 1.0):
            raise ValueError(f"obstacle_prob must lie in [0, 1], got {obstacle_prob!r}")
        if not (0.0 <= float(obstacle_shift)):
            raise ValueError(f"obstacle_shift must be >= 0, got {obstacle_shift!r}")
        if not (0.0 <= float(obstacle_angle) <= np.pi / 2):
            raise ValueError(f"obstacle_angle must lie in [0, pi/2], got {obstacle_angle!r}")
        if not (0.0 <= float(obstacle_clearance) < SIZE / 4):
            raise ValueError(f"obstacle_clearance must lie in [0, {SIZE / 4}), got {obstacle_clearance!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.epsilon = float(epsilon)
        self.reward_type = reward
        self.obstacle_prob = float(obstacle_prob)
        self.obstacle_length = _check_range("obstacle_length", obstacle_length, 0.0, SIZE * np.sqrt(2))
        self.obstacle_position = _check_range("obstacle_position", obstacle_position, 0.0, 1.0)
        self.obstacle_shift = float(obstacle_shift)
        self.obstacle_angle = float(obstacle_angle)
        self.obstacle_clearance = float(obstacle_clearance)
        self.render_mode = render_mode

        high = np.array([SIZE] * 8 + [1.0], dtype=np.float32)
        self.observation_space = spaces.Box(low=np.zeros(9, dtype=np.float32), high=high, dtype=np.float32)
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)

        self._agent = np.zeros(2)
        self._goal = np.zeros(2)
        self._obstacle: Optional[np.ndarray] = None  # shape (2, 2) or None
        self._path: list[np.ndarray] = []

    # ------------------------------------------------------------------ scenario
    def get_scenario(self) -> dict[str, Any]:
        """The current episode's start scenario as `reset` options; replaying it gives the same episode start."""
        start = self._path[0] if self._path else self._agent
        obstacle = None if self._obstacle is None else tuple(map(tuple, self._obstacle.tolist()))
        return {"agent": tuple(start.tolist()), "goal": tuple(self._goal.tolist()), "obstacle": obstacle}

    def _sample_obstacle(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        rng = self.np_random
        direction = goal - start
        norm = np.linalg.norm(direction)
        direction = direction / norm if norm > 0 else np.array([1.0, 0.0])
        normal = np.array([-direction[1], direction[0]])
        for _ in range(100):
            length = rng.uniform(*self.obstacle_length)
            centre = start + rng.uniform(*self.obstacle_position) * (goal - start)
            centre = centre + rng.uniform(-self.obstacle_shift, self.obstacle_shift) * 0.5 * length * normal
            angle = rng.uniform(-self.obstacle_angle, self.obstacle_angle)
            c, s = np.cos(angle), np.sin(angle)
            axis = np.array([c * normal[0] - s * normal[1], s * normal[0] + c * normal[1]])
            ends = np.clip(np.stack([centre - 0.5 * length * axis, centre + 0.5 * length * axis]), 0.0, SIZE)
            if (
                point_segment_distance(start, ends[0], ends[1]) >= self.obstacle_clearance
                and point_segment_distance(goal, ends[0], ends[1]) >= self.obstacle_clearance
            ):
                return ends
        return ends  # pragma: no cover - clearance < SIZE/4 makes 100 failures practically impossible

    def _sample_left(self) -> np.ndarray:
        return np.array([self.np_random.uniform(0.0, SIZE / 2), self.np_random.uniform(0.0, SIZE)])

    def _sample_right(self) -> np.ndarray:
        x = self.np_random.uniform(np.nextafter(SIZE / 2, SIZE), SIZE)
        return np.array([x, self.np_random.uniform(0.0, SIZE)])

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - set(OPTION_KEYS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {list(OPTION_KEYS)}")
        agent = _as_point(options["agent"], "agent") if "agent" in options else self._sample_left()
        goal = _as_point(options["goal"], "goal") if "goal" in options else self._sample_right()
        if "obstacle" in options:
            value = options["obstacle"]
            if value is None:
                obstacle = None
            else:
                try:
                    ends = list(value)
                except TypeError as exc:
                    raise ValueError(f"option 'obstacle' must be ((x1, y1), (x2, y2)) or None, got {value!r}") from exc
                if len(ends) != 2:
                    raise ValueError(f"option 'obstacle' must be ((x1, y1), (x2, y2)) or None, got {value!r}")
                obstacle = np.stack([_as_point(ends[0], "obstacle"), _as_point(ends[1], "obstacle")])
        else:
            # Draw the flag even when the scenario is otherwise fixed, so streams stay aligned.
            has_obstacle = self.np_random.uniform() < self.obstacle_prob
            obstacle = self._sample_obstacle(agent, goal) if has_obstacle else None
        self._agent, self._goal, self._obstacle = agent, goal, obstacle
        self._path = [agent.copy()]
        return self._get_obs(), self._get_info(collision=False)

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action.tolist()}")
        previous = self._agent
        proposed = np.clip(previous + np.clip(action, -1.0, 1.0), 0.0, SIZE)
        collision = self._obstacle is not None and segments_intersect(previous, proposed, self._obstacle[0], self._obstacle[1])
        self._agent = previous if collision else proposed
        self._path.append(self._agent.copy())

        d_prev = float(np.linalg.norm(previous - self._goal))
        d = float(np.linalg.norm(self._agent - self._goal))
        reached = d <= self.epsilon
        reward = GOAL_REWARD if reached else STEP_REWARD
        if self.reward_type == "dense":
            reward += DISTANCE_WEIGHT * (d_prev - d) - COLLISION_PENALTY * float(collision)
        return self._get_obs(), float(reward), bool(reached), False, self._get_info(collision=bool(collision))

    def _get_obs(self) -> np.ndarray:
        obs = np.zeros(9, dtype=np.float32)
        obs[0:2] = self._agent
        obs[2:4] = self._goal
        if self._obstacle is not None:
            obs[4:8] = self._obstacle.reshape(-1)
            obs[8] = 1.0
        return obs

    def _get_info(self, collision: bool) -> dict[str, Any]:
        d = float(np.linalg.norm(self._agent - self._goal))
        reached = d <= self.epsilon
        return {"is_goal_reached": reached, "is_success": reached, "collision": collision, "distance": d}

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # its own canvas: the session's backend is left alone
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4, 4), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        draw_scenario(ax, self.get_scenario(), epsilon=self.epsilon, path=np.array(self._path))
        fig.tight_layout()
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def draw_scenario(ax, scenario: dict[str, Any], epsilon: float, path: Optional[np.ndarray] = None) -> None:
    """Draw square, obstacle (red), goal with its epsilon circle (green), start and path on `ax`."""
    from matplotlib.patches import Circle

    ax.set_xlim(0, SIZE)
    ax.set_ylim(0, SIZE)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if scenario.get("obstacle") is not None:
        (x1, y1), (x2, y2) = scenario["obstacle"]
        ax.plot([x1, x2], [y1, y2], color="red", linewidth=3, label="obstacle")
    gx, gy = scenario["goal"]
    ax.add_patch(Circle((gx, gy), max(epsilon, 0.15), fill=False, color="green", linewidth=1.5))
    ax.plot([gx], [gy], "o", color="green", markersize=5, label="goal")
    ax.plot([scenario["agent"][0]], [scenario["agent"][1]], "s", color="tab:blue", markersize=6, label="start")
    if path is not None and len(path) > 1:
        ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", linewidth=1.2, alpha=0.8)
        ax.plot([path[-1, 0]], [path[-1, 1]], "o", color="tab:blue", markersize=4)
