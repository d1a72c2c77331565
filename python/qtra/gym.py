"""Gymnasium environments: ``qtra/Attitude-v0`` and its native vector env.

Registered on ``import qtra`` when gymnasium is installed (qtra itself does
not need it)::

    import gymnasium, qtra
    env = gymnasium.make("qtra/Attitude-v0", scenario="disturbance")
    envs = gymnasium.make_vec("qtra/Attitude-v0", num_envs=1024, vectorization_mode="vector_entry_point")

Both run on :class:`qtra._qtra.AttitudeBatch`, the closed loop of
``docs/MODEL.md`` §4 driven from outside (``Simulation::observe`` then
``Simulation::act``): the single env is a batch of one, the vector env
steps all N aircraft in one call into Rust (GIL released, rayon over the
envs), so env i of a vector env seeded ``s`` is, bit for bit, the single env
seeded ``s + i``.

**Action** ``Box(-1, 1, (3,), float32)``: the torque command (roll, pitch,
yaw) as a fraction of the aircraft's torque limits u_max, held for
``sim_substeps`` simulation steps of h = ``control_dt / sim_substeps``
(out-of-range values are clipped, NaN is 0).

**Observation** ``Box(-inf, inf, (21,), float32)``, at each control step t_k:

====== ================================================================
index  field
====== ================================================================
0–5    measured state y = [φ, φ̇, θ, θ̇, ψ, ψ̇] (rad, rad/s; with the
       scenario's sensor noise and faults, as a controller sees it)
6–8    reference r = [r_φ, r_θ, r_ψ] (rad)
9–11   ṙ (rad/s)
12–14  r̈ (rad/s²)
15–17  tracking error e = y_angle − r (rad)
18–20  rate error ė = y_rate − ṙ (rad/s)
====== ================================================================

**Reward** per control step, from the true state after it and the action
a: ``−(w_e·Σ|e| + w_u·Σa² + w_c·Σ|a − a_prev|)``, summed over the three
channels — the tuning cost's tracking and chattering terms
(``crates/qtra-tune``: ITAE and Δu over u_max) plus an effort term;
``reward_weights=(w_e, w_u, w_c)``, default ``(1.0, 1e-3, 1e-3)``.

**Terminated** when the true state leaves the envelope: any |angle| >
``max_angle`` (default 1.0 rad ≈ 57°), any |rate| > ``max_rate`` (default
20 rad/s), or a non-finite state. **Truncated** after round(``duration`` /
``control_dt``) control steps, the scenario's end (default 10 s).

**Options**: ``aircraft`` (a :class:`qtra.Aircraft`), ``plant``
(``"nominal"`` | ``"rigid_body"``, with ``allocator``), ``scenario`` (a
paper case's name, a :class:`qtra.Scenario` of built-in shapes, or a
:class:`qtra.ScenarioSampler`: inertia scale, disturbance, noise and
reference drawn per episode), ``control_dt``, ``sim_substeps``,
``duration``, ``max_angle``, ``max_rate``, ``reward_weights``, ``log_dir``
(an existing directory: every finished episode, terminated or truncated, is
written there as ``env{i}_episode{n}.mcap`` with the topics of
``qtra.simulate(log=...)``, controller "python" as for a Python controller; ``qtra.read_log`` reads
it). A bad option raises :class:`qtra.QtraError` naming it.

**Seeding**: ``reset(seed=s)`` seeds the env's generator; each episode then
draws its own seed from it (the scenario draw and the sensor noise), so the
same seed replays the same episodes.

**Autoreset** (vector env): ``AutoresetMode.NEXT_STEP``: the step after the
one that ended env i's episode ignores its action and returns the first
observation of its next episode, with reward 0 and both flags False.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from qtra import _qtra
from qtra._qtra import Aircraft, QtraError

__all__ = ["OBS_DIM", "OBS_FIELDS", "AttitudeEnv", "AttitudeVectorEnv", "register"]

#: Observation width.
OBS_DIM = 21
#: (name, slice) of each observation field.
OBS_FIELDS: tuple[tuple[str, slice], ...] = (
    ("y", slice(0, 6)),
    ("r", slice(6, 9)),
    ("r_dot", slice(9, 12)),
    ("r_ddot", slice(12, 15)),
    ("e", slice(15, 18)),
    ("e_dot", slice(18, 21)),
)

_DEFAULTS: dict[str, Any] = {
    "aircraft": None,
    "plant": "nominal",
    "allocator": None,
    "scenario": "step",
    "control_dt": 0.01,
    "sim_substeps": 10,
    "duration": 10.0,
    "max_angle": 1.0,
    "max_rate": 20.0,
    "reward_weights": (1.0, 1e-3, 1e-3),
    "log_dir": None,
}

Obs = npt.NDArray[np.float32]


def _batch(num_envs: int, threads: int | None, options: dict[str, Any]) -> _qtra.AttitudeBatch:
    unknown = sorted(set(options) - set(_DEFAULTS))
    if unknown:
        raise QtraError(f"unknown option(s) {', '.join(unknown)}; options are: {', '.join(_DEFAULTS)}")
    o = {**_DEFAULTS, **options}
    if o["aircraft"] is not None and not isinstance(o["aircraft"], Aircraft):
        raise QtraError(f"aircraft must be a qtra.Aircraft or None, got {o['aircraft']!r}")
    return _qtra.AttitudeBatch(num_envs, threads=threads, **o)


def _spaces() -> tuple[spaces.Box, spaces.Box]:
    action = spaces.Box(-1.0, 1.0, (3,), np.float32)
    observation = spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
    return action, observation


def _render_mode(render_mode: str | None, allowed: Sequence[str]) -> str | None:
    if render_mode is not None and render_mode not in allowed:
        raise QtraError(f"render_mode must be None or one of {list(allowed)}, got {render_mode!r}")
    return render_mode


class AttitudeEnv(gymnasium.Env[Obs, Obs]):
    """``qtra/Attitude-v0``: one aircraft (see the module for the spaces)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}  # noqa: RUF012 (gymnasium's own convention)

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        self.render_mode = _render_mode(render_mode, self.metadata["render_modes"])
        self._batch = _batch(1, 1, options)
        action, observation = _spaces()
        # Box is generic over float and integer arrays; these two are float32.
        self.action_space = cast("spaces.Space[Obs]", action)
        self.observation_space = cast("spaces.Space[Obs]", observation)
        self._action = np.zeros((1, 3), np.float32)
        self._seeded = False
        self._history: list[tuple[float, Obs]] = []

    @property
    def batch(self) -> _qtra.AttitudeBatch:
        """The engine (a batch of one)."""
        return self._batch

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Obs, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise QtraError(f"reset(options=) takes no options (give them to make), got {options!r}")
        seeds: list[int] | None = None
        if seed is not None:
            seeds = [seed]
        elif not self._seeded:
            # Never seeded: one seed from gymnasium's own (random) generator.
            seeds = [int(self.np_random.integers(0, 2**63))]
        self._seeded = True
        obs = self._batch.reset(seeds)[0].copy()
        t = float(self._batch.time[0])
        self._history = [(t, obs)]
        return obs, {"t": t}

    def step(self, action: Obs) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        self._action[0] = action
        o, r, te, tr = self._batch.step(self._action)
        obs = o[0].copy()
        t = float(self._batch.time[0])
        self._history.append((t, obs))
        return obs, float(r[0]), bool(te[0]), bool(tr[0]), {"t": t}

    def render(self) -> npt.NDArray[np.uint8] | None:
        """``rgb_array``: measured attitude and reference of the episode so far."""
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.4, 4.8), dpi=80)
        canvas = FigureCanvasAgg(fig)
        t = np.array([h[0] for h in self._history])
        obs = np.array([h[1] for h in self._history])
        for c, name in enumerate(("roll φ", "pitch θ", "yaw ψ")):
            ax = fig.add_subplot(3, 1, c + 1)
            ax.plot(t, np.degrees(obs[:, 2 * c]), label="measured")
            ax.plot(t, np.degrees(obs[:, 6 + c]), "--", label="reference")
            ax.set_ylabel(f"{name} (°)")
            if c == 0:
                ax.legend(loc="upper right", fontsize="small")
        fig.axes[-1].set_xlabel("t (s)")
        canvas.draw()  # type: ignore[no-untyped-call]
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()  # type: ignore[no-untyped-call]


class AttitudeVectorEnv(VectorEnv[Obs, Obs, npt.NDArray[Any]]):
    """N aircraft in one call into Rust; ``copy=False`` returns the engine's
    buffers themselves (overwritten by the next step) instead of copies."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self, num_envs: int, *, threads: int | None = None, copy: bool = True, render_mode: str | None = None,
        **options: Any,
    ) -> None:
        self.render_mode = _render_mode(render_mode, [])
        self._batch = _batch(num_envs, threads, options)
        self.num_envs = num_envs
        self.single_action_space, self.single_observation_space = _spaces()
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._copy = copy
        self._seeded = False

    @property
    def batch(self) -> _qtra.AttitudeBatch:
        """The engine."""
        return self._batch

    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """``seed``: an int s seeds env i with s + i (as gymnasium's
        SyncVectorEnv does); a sequence seeds each env; ``options={"reset_mask":
        mask}`` resets only those envs."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        mask = None
        if options:
            extra = sorted(set(options) - {"reset_mask"})
            if extra:
                raise QtraError(f"reset(options=) takes only reset_mask, got {', '.join(extra)}")
            mask = np.asarray(options["reset_mask"], dtype=bool).tolist()
        seeds: list[int] | None = None
        if isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        elif seed is not None:
            seeds = [int(s) for s in seed]
        elif not self._seeded:
            seeds = [int(s) for s in self.np_random.integers(0, 2**63, self.num_envs)]
        self._seeded = True
        obs = self._batch.reset(seeds, mask)
        return (obs.copy() if self._copy else obs), {"t": self._batch.time.copy()}

    def step(
        self, actions: Obs
    ) -> tuple[Obs, npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any], dict[str, Any]]:
        a = np.ascontiguousarray(actions, dtype=np.float32)
        o, r, te, tr = self._batch.step(a)
        if self._copy:
            return o.copy(), r.copy(), te.copy(), tr.copy(), {"t": self._batch.time.copy()}
        return o, r, te, tr, {"t": self._batch.time}


def register() -> None:
    """Registers ``qtra/Attitude-v0`` with gymnasium (``import qtra`` does it)."""
    if "qtra/Attitude-v0" in gymnasium.registry:
        return
    gymnasium.register(
        id="qtra/Attitude-v0",
        entry_point="qtra.gym:AttitudeEnv",
        vector_entry_point="qtra.gym:AttitudeVectorEnv",
        disable_env_checker=False,
    )
