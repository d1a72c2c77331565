"""Gymnasium environments: ``qtra/Attitude-v0`` and its native vector env.

Registered on ``import qtra`` when gymnasium is installed (qtra itself does
not need it)::

    import gymnasium, qtra
    env = gymnasium.make("qtra/Attitude-v0", scenario="disturbance")
    envs = gymnasium.make_vec("qtra/Attitude-v0", num_envs=1024, vectorization_mode="vector_entry_point")

Both run on :class:`qtra._qtra.AttitudeBatch`, the closed loop of
``docs/MODEL.md`` §4 driven from outside (``Simulation::observe`` then
``Simulation::act``; on the nominal plant four envs to a SIMD lane group,
the same bits): the single env is a batch of one, the vector env steps all
N aircraft in one call into Rust (GIL released; on many envs split between
the calling thread and ``threads − 1`` helper threads, as ``docs/API.md``
says), so env i of a
vector env seeded ``s`` is, bit for bit, the single env seeded ``s + i``.

**Action** ``Box(-1, 1, (3,), float32)``: the torque command (roll, pitch,
yaw) as a fraction of the aircraft's torque limits u_max, held for
``sim_substeps`` simulation steps of h = ``control_dt / sim_substeps``
(out-of-range values are clipped, NaN is 0). With ``action="actuators"``
(rigid-body plant only) the learner commands the actuators themselves,
bypassing the allocator: ``Box(-1, 1, (8,), float32)``, four rotor speeds
then four tilts, a_i ↦ ω_min + (a_i + 1)/2 · (ω_max − ω_min) for the
speeds and a_i ↦ a_i · γ_max for the tilts (the aircraft's limits; out of
range is clipped, NaN holds that actuator's previous command). The rotors'
and servos' lags, the servo rate limit and any rotor fault act as always.

**Observation** ``Box(-inf, inf, (21,), float32)``, at each control step t_k
(with ``observation="dict"``, a ``Dict`` of one ``Box`` per field, keyed by
the names below; the vector env's values then have a leading N axis):

====== ======== =======================================================
index  key      field
====== ======== =======================================================
0–5    y        measured state [φ, φ̇, θ, θ̇, ψ, ψ̇] (rad, rad/s; with the
                scenario's sensor noise and faults, as a controller
                sees it)
6–8    r        reference [r_φ, r_θ, r_ψ] (rad)
9–11   r_dot    ṙ (rad/s)
12–14  r_ddot   r̈ (rad/s²)
15–17  e        tracking error y_angle − r (rad)
18–20  e_dot    rate error y_rate − ṙ (rad/s)
====== ======== =======================================================

**Reward** per control step, from the true state after it and the action
a: ``−(w_e·Σ|e| + w_u·Σa² + w_c·Σ|a − a_prev|)``, summed over the three
channels (the sums over a run over all of its components) — the tuning cost's tracking and chattering terms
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
``duration``, ``max_angle``, ``max_rate``, ``reward_weights``,
``observation`` (``"flat"`` | ``"dict"``), ``action`` (``"torque"`` |
``"actuators"``), ``log_dir``
(an existing directory: every finished episode, terminated or truncated, is
written there as ``env{i}_episode{n}.mcap`` with the topics of
``qtra.simulate(log=...)``, controller "python" as for a Python controller; ``qtra.read_log`` reads
it), ``engine`` (``"auto"``: the nominal plant's torque loops fly four
to a SIMD lane group, everything else one closed loop per env; ``"lanes"``
insists on the lane groups, ``"scalar"`` refuses them — the same bits
either way, ``BENCHMARKS.md`` §12 has the speeds). A bad option raises
:class:`qtra.QtraError` naming it.

**Seeding**: ``reset(seed=s)`` seeds the env's generator; each episode then
draws its own seed from it (the scenario draw and the sensor noise), so the
same seed replays the same episodes.

**Autoreset** (vector env): ``AutoresetMode.NEXT_STEP``: the step after the
one that ended env i's episode ignores its action and returns the first
observation of its next episode, with reward 0 and both flags False.

**Render** ``render_mode="rgb_array"``: the measured attitude and the
reference of the episode so far, one panel per channel; the vector env
returns one such frame for each of its first ``render_envs`` envs (default
4), each from that env's current episode.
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

__all__ = ["OBSERVATIONS", "OBS_DIM", "OBS_FIELDS", "AttitudeEnv", "AttitudeVectorEnv", "register"]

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
#: The observation layouts: one flat ``Box`` or a ``Dict`` keyed by field.
OBSERVATIONS = ("flat", "dict")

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
    "action": "torque",
    "log_dir": None,
    "engine": "auto",
}

Obs = npt.NDArray[np.float32]
#: An observation: the flat array, or (``observation="dict"``) its fields.
Observation = Obs | dict[str, Obs]


def _batch(num_envs: int, threads: int | None, options: dict[str, Any]) -> tuple[_qtra.AttitudeBatch, bool]:
    """The engine for ``options``, and whether observations are dicts."""
    known = [*_DEFAULTS, "observation"]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise QtraError(f"unknown option(s) {', '.join(unknown)}; options are: {', '.join(known)}")
    o = {**_DEFAULTS, **options}
    layout = o.pop("observation", "flat")
    if layout not in OBSERVATIONS:
        raise QtraError(f"observation must be one of {list(OBSERVATIONS)}, got {layout!r}")
    if o["aircraft"] is not None and not isinstance(o["aircraft"], Aircraft):
        raise QtraError(f"aircraft must be a qtra.Aircraft or None, got {o['aircraft']!r}")
    return _qtra.AttitudeBatch(num_envs, threads=threads, **o), layout == "dict"


def _spaces(batch: _qtra.AttitudeBatch, as_dict: bool) -> tuple[spaces.Box, spaces.Space[Any]]:
    action = spaces.Box(-1.0, 1.0, (batch.action_dim,), np.float32)
    if as_dict:
        fields: dict[str, spaces.Space[Any]] = {
            name: spaces.Box(-np.inf, np.inf, (sl.stop - sl.start,), np.float32) for name, sl in OBS_FIELDS
        }
        return action, spaces.Dict(fields)
    return action, spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)


def _fields(flat: Obs) -> dict[str, Obs]:
    """The fields of flat observations (the last axis), as views."""
    return {name: flat[..., sl] for name, sl in OBS_FIELDS}


def _draw(history: list[tuple[float, Obs]]) -> npt.NDArray[np.uint8]:
    """Measured attitude and reference over ``history`` ((t, flat obs) pairs)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), dpi=80)
    canvas = FigureCanvasAgg(fig)
    t = np.array([h[0] for h in history])
    obs = np.array([h[1] for h in history])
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


def _render_mode(render_mode: str | None, allowed: Sequence[str]) -> str | None:
    if render_mode is not None and render_mode not in allowed:
        raise QtraError(f"render_mode must be None or one of {list(allowed)}, got {render_mode!r}")
    return render_mode


class AttitudeEnv(gymnasium.Env[Observation, Obs]):
    """``qtra/Attitude-v0``: one aircraft (see the module for the spaces)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}  # noqa: RUF012 (gymnasium's own convention)

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        self.render_mode = _render_mode(render_mode, self.metadata["render_modes"])
        self._batch, self._dict = _batch(1, 1, options)
        action, observation = _spaces(self._batch, self._dict)
        # Box is generic over float and integer arrays; these are float32.
        self.action_space = cast("spaces.Space[Obs]", action)
        self.observation_space = cast("spaces.Space[Observation]", observation)
        self._action = np.zeros((1, self._batch.action_dim), np.float32)
        self._seeded = False
        self._history: list[tuple[float, Obs]] = []

    @property
    def batch(self) -> _qtra.AttitudeBatch:
        """The engine (a batch of one)."""
        return self._batch

    def _out(self, flat: Obs) -> Observation:
        return _fields(flat) if self._dict else flat

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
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
        return self._out(obs), {"t": t}

    def step(self, action: Obs) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        self._action[0] = action
        o, r, te, tr = self._batch.step(self._action)
        obs = o[0].copy()
        t = float(self._batch.time[0])
        self._history.append((t, obs))
        return self._out(obs), float(r[0]), bool(te[0]), bool(tr[0]), {"t": t}

    def render(self) -> npt.NDArray[np.uint8] | None:
        """``rgb_array``: measured attitude and reference of the episode so far."""
        if self.render_mode != "rgb_array":
            return None
        return _draw(self._history)


class AttitudeVectorEnv(VectorEnv[Observation, Obs, npt.NDArray[Any]]):
    """N aircraft in one call into Rust; ``copy=False`` returns the engine's
    buffers themselves (overwritten by the next step) instead of copies."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int,
        *,
        threads: int | None = None,
        copy: bool = True,
        render_mode: str | None = None,
        render_envs: int = 4,
        **options: Any,
    ) -> None:
        self.render_mode = _render_mode(render_mode, self.metadata["render_modes"])
        if isinstance(render_envs, bool) or not isinstance(render_envs, int) or render_envs < 1:
            raise QtraError(f"render_envs must be an integer >= 1, got {render_envs!r}")
        self._batch, self._dict = _batch(num_envs, threads, options)
        self.num_envs = num_envs
        self.single_action_space, self.single_observation_space = _spaces(self._batch, self._dict)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._copy = copy
        self._seeded = False
        # The drawn envs' episodes so far (rendering only), and which of
        # them ended at the last step (their next step starts a new one).
        self._drawn = min(render_envs, num_envs) if render_mode == "rgb_array" else 0
        self._histories: list[list[tuple[float, Obs]]] = [[] for _ in range(self._drawn)]
        self._ended = np.zeros(self._drawn, dtype=bool)

    def _record(self, obs: Obs, restarted: npt.NDArray[np.bool_]) -> None:
        t = self._batch.time
        for i in range(self._drawn):
            if restarted[i]:
                self._histories[i] = []
            self._histories[i].append((float(t[i]), obs[i].copy()))

    def _out(self, flat: Obs) -> Observation:
        flat = flat.copy() if self._copy else flat
        return _fields(flat) if self._dict else flat

    @property
    def batch(self) -> _qtra.AttitudeBatch:
        """The engine."""
        return self._batch

    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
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
        if self._drawn:
            reset = np.ones(self._drawn, dtype=bool) if mask is None else np.asarray(mask[: self._drawn], dtype=bool)
            self._record(obs, reset)
            self._ended &= ~reset
        return self._out(obs), {"t": self._batch.time.copy()}

    def step(
        self, actions: Obs
    ) -> tuple[Observation, npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any], dict[str, Any]]:
        a = np.ascontiguousarray(actions, dtype=np.float32)
        o, r, te, tr = self._batch.step(a)
        if self._drawn:
            self._record(o, self._ended)
            self._ended = (te | tr)[: self._drawn]
        if self._copy:
            return self._out(o), r.copy(), te.copy(), tr.copy(), {"t": self._batch.time.copy()}
        return self._out(o), r, te, tr, {"t": self._batch.time}

    def render(self) -> tuple[npt.NDArray[np.uint8], ...] | None:
        """``rgb_array``: one frame per drawn env (the first ``render_envs``),
        its current episode's measured attitude and reference."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(_draw(h) for h in self._histories)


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
