"""LESO, LESOF and SCFO on the two longitudinal channels (docs/design.md §7), batch-ready.

Common interface: ``update(y, u, dt, horizontal=None, rates=None) -> (x̂, d̂)`` with

* y = (θ, z) measured [rad, m], shape (..., 2); a row containing NaN means "no new
  measurement this tick" (mocap divisor, dropout): that row only predicts;
* u = (δ, σ_T), the command applied over the last period (the previous tick's command,
  docs/design.md §4);
* horizontal = (x, u) [m, m/s] from the measurement (aerodynamics need the airspeed);
* rates = (q, w) [rad/s, m/s] measured, used only by the start (below);
* x̂ = (θ̂, ẑ, q̂, ŵ) and d̂ = (d̂_q, d̂_w) = x̂₃ − f(x̂₁, x̂₂) at the update instant.

**Start from the first measurement and the trim.** A new observer waits for its first
measurement (``started`` False per row; until then a row only predicts from the still-air
hover point at the origin, an estimate nobody should use). The update that brings a row's
first finite y starts that row there instead of correcting: x̂₁ = y, x̂₂ = the measured rates
(0 when not given), x̂₃ = −b(x̂, u) — the total term that holds the vehicle at rest under the
command it is holding (the trim at a run's start), so x̂₂ does not move —, x̂₄ = 0, and the
actuator model at rest at u. Starting from a fixed guess instead (the origin) made the first
innovation e = y − x̄₁ as large as the start position (1 m in ``paper_fawg_hover``), which the
gains turn into d̂_w ≈ −300 m/s² and a 0.25 m drop of the SSMC. :meth:`Observer.reset` is an
explicit start (it marks every row started); :meth:`Observer.wait_for_measurement` re-arms.

Model split (see :mod:`stvtol_control.model`): f(x) = a(x, u₀), b(x, u) = a(x, u) − a(x, u₀).

Actuator model (``ObserverConfig.actuator_model``, an extension of docs/design.md §7, off in the
plain observers): the command is passed through the nominal servo/motor lag model
(:mod:`stvtol_control.actuator_model`) and b uses the mean modelled actuator state over the
period, so x̂₃ tracks only the disturbance the model does not know; the published d̂ adds the
modelled lag term a(x̂, u_a) − a(x̂, u_cmd) back, to stay in the ground truth's convention.
One update at tick k (period Δt, forward Euler, then correction with the newest y_k):

    predict   x̄₁ = x̂₁ + Δt x̂₂
              x̄₂ = x̂₂ + Δt (x̂₃ + b(x̂, u))
              x̄₃ = x̂₃ + Δt [J₁(x̂) x̂₂ + J₂(x̂)(x̂₃ + b(x̂, u)) + x̂₄]     (SCFO; LESO: x̂₃)
              x̄₄ = x̂₄
    correct   e = y_k − x̄₁;  x̂_i = x̄_i + Δt·g_i(e)

with g_i(e) = β_i e (LESO, SCFO) or β₁e, β₂ fal(e, ½, δ_f), β₃ fal(e, ¼, δ_f) (LESOF). The
linearised error propagation Φ = (I − Δt L C)(I + Δt A₀) is checked for ρ(Φ) < 1 at start and
whenever Δt changes (:mod:`stvtol_control.gains`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_common.compiled import Specialised
from stvtol_control.actuator_model import ActuatorModel
from stvtol_control.gains import (
    ObserverStabilityError,
    check_discrete_stability,
    leso_gains,
    scfo_gains,
)
from stvtol_control.kernels import observers as _k
from stvtol_control.kernels.observers import ObserverConstants, observer_rows, refresh_rows
from stvtol_control.model import ChannelModel
from stvtol_control.rows import as_rows

Array = NDArray[np.float64]

OBSERVER_KINDS = ("scfo", "leso", "lesof")


def fal(error: ArrayLike, alpha: float, delta: ArrayLike) -> Array:
    """Han's fal (:func:`stvtol_control.kernels.observers.fal`) elementwise."""
    e, d = np.broadcast_arrays(np.asarray(error, dtype=float), np.asarray(delta, dtype=float))
    return np.array([_k.fal(float(x), float(alpha), float(y))
                     for x, y in zip(e.ravel(), d.ravel(), strict=True)]).reshape(e.shape)


@dataclass(frozen=True)
class ObserverConfig:
    """Settings shared by all observers. ``fal_delta`` is LESOF's δ_f per channel (θ [rad],
    z [m]); ``use_jacobians``/``use_rate_state`` are the SCFO ablation switches."""

    omega: float = 30.0
    dt: float = 0.005
    fal_delta: tuple[float, float] = (0.02, 0.01)
    use_jacobians: bool = True
    use_rate_state: bool = True
    pole_ratios: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    #: Feed the model the modelled actuator state instead of the raw command (see
    #: :class:`Observer`); False is the plain docs/design.md §7 observer.
    actuator_model: bool = False


class Observer:
    """Base class: state arrays z[..., i, c] = x̂_{i+1} of channel c (θ, z); one update is
    :func:`stvtol_control.kernels.observers.observer_rows` for a batch and one run alike."""

    kind = "base"
    order = 3
    #: The kernels' number of the kind.
    kernel_kind = _k.LESO

    def __init__(self, model: ChannelModel, config: ObserverConfig,
                 batch_shape: tuple[int, ...] = (), gains: ArrayLike | None = None) -> None:
        self.model = model
        self.config = config
        self.batch_shape = tuple(batch_shape)
        self.gains: Array = (np.asarray(gains, dtype=float) if gains is not None
                             else self.design_gains(config.omega))
        if self.gains.shape != (2, self.order):
            raise ObserverStabilityError(
                f"{self.kind}: gains must have shape (2, {self.order}), got {self.gains.shape}")
        self._checked_dt: float | None = None
        self.spectral_radius = self.check(config.dt)
        p = model.params
        self.actuators = ActuatorModel(p.servo_time_constant, p.motor_time_constant,
                                       p.servo_max_rate, config.dt,
                                       np.broadcast_to(model.reference_input,
                                                       self.batch_shape + (2,)))
        self._kernel_gains = np.zeros((2, 4))
        self._kernel_gains[:, :self.order] = self.gains
        delta = np.broadcast_to(np.asarray(config.fal_delta, dtype=float), (2,))
        self.constants = ObserverConstants(
            self.kernel_kind, self.order, int(config.use_jacobians),
            int(config.use_rate_state), int(config.actuator_model), float(delta[0]),
            float(delta[1]), self.actuators.constants)
        self._lag_term: Array = np.zeros(self.batch_shape + (2,))
        self.z: Array = np.zeros(self.batch_shape + (self.order, 2))
        self.horizontal: Array = np.zeros(self.batch_shape + (2,))
        self._f: Array = np.zeros(self.batch_shape + (2,))
        self._j1: Array = np.zeros(self.batch_shape + (2, 2))
        self._j2: Array = np.zeros(self.batch_shape + (2, 2))
        self._started = np.zeros(self.batch_shape, dtype=np.int64)
        self.last_error: Array = np.zeros(self.batch_shape + (2,))
        # A single run's tick inputs (y, u, rates) as the kernel's (1, 2) rows, refilled each
        # update; and the kernel's state views with the arrays they view (kernel_arguments).
        self._input_rows = (np.empty((1, 2)), np.empty((1, 2)), np.empty((1, 2)))
        self._kernel_views: tuple[tuple[int, ...], tuple, tuple] = ((), (), ())
        #: observer_rows for one run's arguments, through their specialisation (looked up
        #: again when the arguments change, kernel_arguments).
        self._kernel = Specialised(observer_rows)
        self.wait_for_measurement()

    @property
    def started(self) -> NDArray[np.bool_]:
        """Which rows have started from a measurement (module docstring)."""
        return self._started != 0

    @started.setter
    def started(self, value: ArrayLike) -> None:
        self._started = np.array(np.broadcast_to(np.asarray(value, dtype=bool),
                                                 self.batch_shape), dtype=np.int64)

    # -- design ----------------------------------------------------------------------------
    def design_gains(self, omega: float) -> Array:
        """Per-channel gains (2, order) from the bandwidth ω_o."""
        return np.tile(leso_gains(omega), (2, 1))

    def linearised_gains(self) -> Array:
        """Small-error gains of the innovation terms (LESOF overrides)."""
        return self.gains

    def stability_jacobians(self) -> tuple[Array | None, Array | None]:
        """Jacobians entering the linear error dynamics (None: not modelled)."""
        return None, None

    def check(self, dt: float) -> float:
        """ρ of the discrete error propagation at Δt; raises when unstable."""
        j1, j2 = self.stability_jacobians()
        rho = check_discrete_stability(self.kind, self.linearised_gains(), dt, j1, j2)
        self._checked_dt = dt
        return rho

    # -- state -----------------------------------------------------------------------------
    def wait_for_measurement(self) -> None:
        """Forget the estimate: every row starts again from its next measurement (module
        docstring). Until then the state is the still-air hover point at the origin."""
        self.reset(np.broadcast_to(self.model.hover_x1, self.batch_shape + (2,)))
        self.started = False

    def reset(self, x1: ArrayLike, x2: ArrayLike | None = None,
              total: ArrayLike | None = None, horizontal: ArrayLike | None = None) -> None:
        """Start explicitly at x̂₁ = x1 [rad, m], x̂₂ = x2 [rad/s, m/s] (default 0), x̂₃ = total
        [rad/s², m/s²] (default f(x̂): d̂ = 0), x̂₄ = 0; actuator model at the reference input.
        Every row counts as started (no start from the first measurement)."""
        shape = self.batch_shape + (2,)
        self.z = np.zeros(self.batch_shape + (self.order, 2))
        self.z[..., 0, :] = np.broadcast_to(np.asarray(x1, dtype=float), shape)
        if x2 is not None:
            self.z[..., 1, :] = np.broadcast_to(np.asarray(x2, dtype=float), shape)
        if horizontal is not None:
            self.horizontal = np.broadcast_to(np.asarray(horizontal, float), shape).copy()
        self._refresh_model_terms()
        self.z[..., 2, :] = self._f if total is None else np.broadcast_to(
            np.asarray(total, dtype=float), shape)
        if hasattr(self, "actuators"):
            self.actuators.reset(np.broadcast_to(self.model.reference_input, shape))
            self._lag_term = np.zeros(shape)
        self.started = True

    def load_state(self, z: ArrayLike, horizontal: ArrayLike | None = None,
                   started: ArrayLike | None = None) -> None:
        """Take over an estimate (z rows beyond this observer's order are dropped/zeroed);
        ``started``: which rows the estimate was started for (default: all)."""
        z = np.asarray(z, dtype=float)
        new = np.zeros(self.batch_shape + (self.order, 2))
        rows = min(self.order, z.shape[-2])
        new[..., :rows, :] = z[..., :rows, :]
        self.z = new
        if horizontal is not None:
            self.horizontal = np.broadcast_to(np.asarray(horizontal, float),
                                              self.batch_shape + (2,)).copy()
        self.started = True if started is None else started
        self._refresh_model_terms()

    @property
    def estimate(self) -> Array:
        """x̂ = (θ̂, ẑ, q̂, ŵ), shape (..., 4)."""
        return np.concatenate([self.z[..., 0, :], self.z[..., 1, :]], axis=-1)

    @property
    def disturbance(self) -> Array:
        """d̂ = (d̂_q, d̂_w), shape (..., 2), in the ground truth's convention (relative to the
        last command): x̂₃ − f(x̂), plus with the actuator model the modelled lag term
        a(x̂, u_a) − a(x̂, u_cmd)."""
        return _disturbance(self.z[..., 2, :], self._f, self._lag_term)

    @property
    def external_disturbance(self) -> Array:
        """x̂₃ − f(x̂): the disturbance relative to the modelled actuator state."""
        return self.z[..., 2, :] - self._f

    @property
    def total(self) -> Array:
        """x̂₃ = F̂ = f + d̂ (the state compensation function), shape (..., 2)."""
        return self.z[..., 2, :].copy()

    uses_jacobians = False

    def _refresh_model_terms(self) -> None:
        """Cache f(x̂) (and J₁, J₂ for the SCFO) at the current estimate."""
        refresh_rows(self.model.constants, int(self.uses_jacobians),
                     self.z.reshape(-1, 2 * self.order), self.horizontal.reshape(-1, 2),
                     self._f.reshape(-1, 2), self._j1.reshape(-1, 4), self._j2.reshape(-1, 4))

    # -- update ----------------------------------------------------------------------------
    def update(self, y: ArrayLike, u: ArrayLike, dt: float,
               horizontal: ArrayLike | None = None,
               rates: ArrayLike | None = None) -> tuple[Array, Array]:
        """One tick: predict over Δt with u, correct with y (rows with NaN only predict); a row
        whose first measurement this is starts there instead (module docstring).

        y = (θ, z) [rad, m], u = (δ [rad], σ_T), dt [s], horizontal = (x [m], u [m/s]),
        rates = measured (q [rad/s], w [m/s]) for the start (default 0). Returns
        (:attr:`estimate`, :attr:`disturbance`)."""
        self.step(y, u, dt, horizontal, rates)
        return self.estimate, self.disturbance

    def step(self, y: ArrayLike, u: ArrayLike, dt: float, horizontal: ArrayLike | None = None,
             rates: ArrayLike | None = None) -> None:
        """:meth:`update` without building its returned arrays (a node reads
        :meth:`run_values` after it)."""
        if dt != self._checked_dt:
            self.check(dt)
        shape = self.batch_shape
        if horizontal is not None:
            self.horizontal[...] = np.asarray(horizontal, float)
        prefix, states = self.kernel_arguments()
        if shape:
            observer_rows(*prefix, float(dt), as_rows(y, shape, 2), as_rows(u, shape, 2),
                          as_rows(0.0 if rates is None else rates, shape, 2), *states)
            return
        # One run: the inputs go into its own (1, 2) rows, and the kernel is called through
        # the specialisation the dispatcher picked for these very arguments.
        y_rows, u_rows, rate_rows = self._input_rows
        y_rows[0] = y
        u_rows[0] = u
        rate_rows[0] = 0.0 if rates is None else rates
        self._kernel(*prefix, float(dt), y_rows, u_rows, rate_rows, *states)

    def run_values(self) -> tuple[list[float], list[float], list[float]]:
        """A single run's (batch shape ()) :attr:`estimate` [θ̂, ẑ, q̂, ŵ], :attr:`disturbance`
        [d̂_q, d̂_w] and :attr:`horizontal` [x, u] as Python floats (the same numbers)."""
        z, f, lag = self.z.tolist(), self._f.tolist(), self._lag_term.tolist()
        return (z[0] + z[1],
                [_disturbance(z[2][0], f[0], lag[0]), _disturbance(z[2][1], f[1], lag[1])],
                self.horizontal.tolist())

    def kernel_arguments(self) -> tuple[tuple, tuple]:
        """What :meth:`update` hands :func:`~stvtol_control.kernels.observers.observer_rows`
        besides Δt and the tick's y, u and rates: (constants, state arrays). The arrays are the
        observer's own, updated in place (z, horizontal, f, J₁, J₂, started, actuator model,
        lag term, last innovation); the batch engine (``stvtol_campaign.engine``) steps the
        observer through them."""
        constants = (self.model.constants, self.constants, self._kernel_gains)
        arrays = (self.z, self.horizontal, self._f, self._j1, self._j2, self._started,
                  self.actuators.state, self._lag_term, self.last_error)
        # The views are remade when one of those objects was replaced (reset, load_state, …);
        # the cache keeps them alive, so an id is never reused meanwhile.
        ids = tuple(map(id, constants + arrays))
        known, prefix, views = self._kernel_views
        if ids != known:
            z, horizontal, f, j1, j2, started, actuators, lag, last_error = arrays
            prefix = constants
            views = (z.reshape(-1, 2 * self.order), horizontal.reshape(-1, 2),
                     f.reshape(-1, 2), j1.reshape(-1, 4), j2.reshape(-1, 4),
                     started.reshape(-1, 1), actuators.reshape(-1, 2), lag.reshape(-1, 2),
                     last_error.reshape(-1, 2))
            self._kernel_views = (ids, prefix, views)
            self._kernel.forget()
        return prefix, views


def _disturbance(total: Array | float, f: Array | float, lag: Array | float) -> Array | float:
    """d̂ = x̂₃ − f(x̂) + lag term (:attr:`Observer.disturbance`), of arrays or of floats."""
    return total - f + lag


class LESO(Observer):
    """Linear ESO: x̂̇₃ = β₃e, gains (3ω_o, 3ω_o², ω_o³)."""

    kind = "leso"
    order = 3


class LESOF(Observer):
    """LESO with β₂·fal(e, ½, δ_f) and β₃·fal(e, ¼, δ_f); δ_f per channel."""

    kind = "lesof"
    order = 3
    kernel_kind = _k.LESOF

    def linearised_gains(self) -> Array:
        """For |e| ≤ δ_f: (β₁, β₂ δ_f^(−1/2), β₃ δ_f^(−3/4))."""
        delta = np.asarray(self.config.fal_delta, dtype=float)
        if delta.shape != (2,) or np.any(delta <= 0.0) or not np.all(np.isfinite(delta)):
            raise ObserverStabilityError(f"lesof: fal_delta {delta.tolist()} must be 2 values > 0")
        scale = np.stack([np.ones(2), delta ** -0.5, delta ** -0.75], axis=-1)
        return self.gains * scale


class SCFO(Observer):
    """State compensation function observer (docs/design.md §7): Jacobian-embedded x̂₃ and x̂₄.

    Ablations: ``use_jacobians=False`` drops J₁x̂₂ + J₂(x̂₃ + b); ``use_rate_state=False``
    drops x̂₄ (β₄ = 0, x̂₄ ≡ 0) keeping β₁–β₃.
    """

    kind = "scfo"
    order = 4
    kernel_kind = _k.SCFO

    @property
    def uses_jacobians(self) -> bool:  # type: ignore[override]
        return self.config.use_jacobians

    def design_gains(self, omega: float) -> Array:
        j1, j2 = self.model.hover_jacobians() if self.config.use_jacobians else (
            np.zeros((2, 2)), np.zeros((2, 2)))
        gains = scfo_gains(omega, j1, j2, self.config.pole_ratios)
        if not self.config.use_rate_state:
            gains[:, 3] = 0.0
        return gains

    def linearised_gains(self) -> Array:
        """Without x̂₄ (switched off, or β₄ = 0 so it is never injected and stays 0) the error
        system is third order: ḋ is an input, not a state."""
        if self.config.use_rate_state and np.any(self.gains[:, 3] != 0.0):
            return self.gains
        return self.gains[:, :3]

    def stability_jacobians(self) -> tuple[Array | None, Array | None]:
        if not self.config.use_jacobians:
            return None, None
        return self.model.hover_jacobians()


OBSERVER_CLASSES: dict[str, type[Observer]] = {"scfo": SCFO, "leso": LESO, "lesof": LESOF}


def make_observer(kind: str, model: ChannelModel, config: ObserverConfig,
                  batch_shape: tuple[int, ...] = ()) -> Observer:
    """Build the observer ``kind`` (scfo | leso | lesof); raises ValueError on an unknown kind."""
    if kind not in OBSERVER_CLASSES:
        raise ValueError(f"observer kind '{kind}' is not one of {list(OBSERVER_CLASSES)}")
    return OBSERVER_CLASSES[kind](model, config, batch_shape)
