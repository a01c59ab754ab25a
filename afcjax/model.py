"""The quarter-car vector field and its controllers (MODEL.md sections 1-4).

State vector (one lane), all from static equilibrium:
  0 zs, 1 vs      body displacement (m) and velocity (m/s)
  2 zu, 3 vu      wheel displacement (m) and velocity (m/s)
  4 q             `filtered` loop: low-pass estimate of the disturbance, N
  5 mhat          estimated mass M^, kg
  6 fa_lag        actuator output when a lag is on, N
  7 hold          `sampled` loop: held force command F_a[k], N
  8.. quadratures of the metrics (left out of the error norm):
  8 int e^2, 9 int t|e|, 10 int accel^2, 11 int fa^2, 12 int Ft, 13 int Ft^2, 14 int |e| over the last 2 s
  15 spare (always 0): two blocks of 8 rows, see vector_field
With ride metrics on (params.ride_on), the layout() grows to four blocks of 8:
  8..15 the Wk filter states (ride.py; in the error norm), then the quadratures at 16..23, and
  24.. windowed ride quadratures over [t_w, t_end]: 24 int a_w^2, 25 int a_w^4, 26 int accel^2,
  27 int Ft, 28 int Ft^2, 29 liftoff time, 30 int |F_a (vs - vu)|, 31 spare
"""
from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from . import ride
from .params import Params, Static, _pytree, ride_on
from .roads import external_force, iso_coefficients, road_height

ZS, VS, ZU, VU, Q, MH, FA, HOLD = range(8)
E2, TE, A2, F2, FT, FT2, ESS = range(7)  # quadrature rows, from Layout.quad
W_A2, W_A4, W_ACC2, W_FT, W_FT2, W_LIFT, W_POWER = range(7)  # ride quadratures, from Layout.ride
BLOCK = 8
N_STATE = 16  # without ride metrics
N_DYNAMIC = 8  # rows 0..7: what observe() needs; the quadratures (and the spare row) follow
ERROR_MASK = tuple([True] * 8 + [False] * 8)
OBS = ("zs", "zu", "zr", "e", "accel", "fa", "mhat", "e_abs_after_2s", "travel_abs", "fhat")


class Layout(NamedTuple):
    n_state: int
    n_dynamic: int  # rows f, observe() and extremes() read; all in the error norm
    wk: int | None  # first Wk row
    quad: int  # first quadrature row
    ride: int | None  # first windowed ride quadrature row

    @property
    def error_mask(self):
        return tuple([True] * self.n_dynamic + [False] * (self.n_state - self.n_dynamic))


def layout(static: Static) -> Layout:
    """The state rows of a configuration: the ride blocks cost nothing where they are off."""
    if ride_on(static):
        return Layout(4 * BLOCK, 2 * BLOCK, BLOCK, 2 * BLOCK, 3 * BLOCK)
    return Layout(N_STATE, N_DYNAMIC, None, BLOCK, None)


@_pytree
class Prepared(Params):
    """Params plus what a solve computes once per lane, before the loop: the iso8608 road's
    Clenshaw coefficients (roads.iso_coefficients), or None."""
    lines: object = None


def prepare(static: Static, p: Params) -> Prepared:
    lines = iso_coefficients(p.disturbance.road, static.road_lines) if static.road == "iso8608" else None
    return Prepared(**{k: getattr(p, k) for k in Params.__dataclass_fields__}, lines=lines)


def road(static: Static, p: Params, t):
    """z_r(t). Plain Params (a vector field called directly) compute the road's lines here."""
    lines = p.lines if isinstance(p, Prepared) else prepare(static, p).lines
    return road_height(static.road, p.disturbance.road, t, lines, static.road_lines)


def ride_start(p: Params):
    """t_w, the start of the ride window, s."""
    r = p.disturbance.road
    return r.onset + r.fade + p.ride.delay


def initial_state(p: Params, dtype, static: Static | None = None) -> jnp.ndarray:
    """Zero state (static equilibrium) with M^ = M^_0; shape (n_state,) + shape of the parameters."""
    n = N_STATE if static is None else layout(static).n_state
    y = jnp.zeros((n,) + jnp.shape(p.afc.mass0), dtype)
    return y.at[MH].set(p.afc.mass0)


def sprung_mass(p: Params):
    return p.vehicle.ms0 + p.vehicle.payload


def body_forces(static: Static, p: Params, t, y):
    """S: every force on the body except the actuator's, N (upward positive)."""
    v = p.vehicle
    s = v.ks * (y[ZU] - y[ZS]) + v.c * (y[VU] - y[VS])
    if static.stops is not False:  # None (not resolved from a batch): compiled in, as lag
        s = s + stop_force(p, y)
    return s - external_force(p.disturbance, t) - v.payload_weight * v.payload * v.g


def stop_force(p: Params, y):
    """Bump stops: a stiff spring beyond |z_s - z_u| > gap, on the body (upward positive)."""
    d = y[ZS] - y[ZU]
    gap = p.stops.gap
    return -p.stops.k * (d - jnp.clip(d, -gap, gap))


def static_wheel_load(p: Params):
    """(m_s0 + m_u) g: the nominal tyre contact force; payload and constant force act through
    the tyre deflection, since displacements are from the nominal equilibrium (MODEL.md 8.2)."""
    return (p.vehicle.ms0 + p.vehicle.mu) * p.vehicle.g


def tyre_force(static: Static, p: Params, y, zr):
    """(k_t (z_u - z_r) as the wheel feels it, the unfloored value): the tyre's force on the
    wheel is minus the first. A unilateral tyre cannot pull: the contact force
    F0 - k_t (z_u - z_r) is floored at 0."""
    ft = p.vehicle.kt * (y[ZU] - zr)
    if static.unilateral is False:
        return ft, ft
    return jnp.where(p.tyre.unilateral > 0, jnp.minimum(ft, static_wheel_load(p)), ft), ft


def pd_force(p: Params, y):
    e = p.reference.height - y[ZS]
    return p.gains.ka * (p.gains.kp * e - p.gains.kd * y[VS])


# Static.lag / Static.saturation False: no scenario of the batch has a lag (tau > 0) or a finite
# f_max, so those branches are left out of the program. Same results; +7% measured, mostly
# because the recorded F_a then needs no interpolated lag state (benchmarks/NOTES.md).
def _saturate(static: Static, p: Params, u):
    return u if static.saturation is False else jnp.clip(u, -p.actuator.f_max, p.actuator.f_max)


def _lagged(static: Static, p: Params, u, y):
    """Measured actuator output: the lag state if tau > 0, else the (saturated) command."""
    if static.lag is False:
        return _saturate(static, p, u)
    return jnp.where(p.actuator.tau > 0, y[FA], _saturate(static, p, u))


def command(static: Static, p: Params, y):
    """The force command of every controller but the `ideal` AFC loop (which needs S)."""
    if static.controller == "passive":
        return jnp.zeros_like(y[ZS])
    if static.controller == "pd":
        return pd_force(p, y)
    if static.loop == "filtered":
        return pd_force(p, y) + y[Q]
    return y[HOLD]  # sampled: the held command


def actuator(static: Static, p: Params, t, y):
    """(F_a measured, command into the lag, body force sum S)."""
    S = body_forces(static, p, t, y)
    if static.controller == "afc" and static.loop == "ideal":  # solve the algebraic loop: M^ zs'' = Ka PD
        return (sprung_mass(p) / y[MH]) * pd_force(p, y) - S, jnp.zeros_like(S), S
    u = command(static, p, y)
    return _lagged(static, p, u, y), _saturate(static, p, u), S


def vector_field(static: Static):
    def f(t, y, p: Params):
        v = p.vehicle
        m_s = sprung_mass(p)
        fa, u, S = actuator(static, p, t, y)
        zr = road(static, p, t)
        ft, ft_free = tyre_force(static, p, y, zr)
        a_s = (S + fa) / m_s
        wheel = -ft - v.ks * (y[ZU] - y[ZS]) - v.c * (y[VU] - y[VS]) - fa
        a_u = (wheel if static.stops is False else wheel - stop_force(p, y)) / v.mu
        e = p.reference.height - y[ZS]
        zero = jnp.zeros_like(a_s)
        dq = (fa - y[MH] * a_s - y[Q]) / p.afc.tau_f if (static.controller == "afc" and static.loop == "filtered") else zero
        if static.controller == "afc" and static.mass == "ilc":
            dm = p.gains.A * e - p.gains.B * y[VS]
            dm = jnp.where((y[MH] <= p.afc.mass_min) & (dm < 0), 0.0, dm)
            dm = jnp.where((y[MH] >= p.afc.mass_max) & (dm > 0), 0.0, dm)
        else:
            dm = zero
        if static.lag is False:
            dfa = zero
        else:
            tau = jnp.where(p.actuator.tau > 0, p.actuator.tau, 1.0)
            dfa = jnp.where(p.actuator.tau > 0, (u - y[FA]) / tau, 0.0)
        in_window = t >= static.t_end - 2.0
        # Two stacks of 8 rows, not one of 15: XLA CPU fuses a concatenate of at most 8
        # operands with the arithmetic that feeds it, so a stage is ~5 fusions instead of
        # ~20 one-row ones (+18% throughput, compile 3.1 -> 2.3 s; benchmarks/NOTES.md).
        dynamic = jnp.stack([y[VS], a_s, y[VU], a_u, dq, dm, dfa, zero])
        quadratures = jnp.stack([
            e**2, t * jnp.abs(e), a_s**2, fa**2, ft, ft**2, jnp.where(in_window, jnp.abs(e), 0.0), zero,
        ])
        if not ride_on(static):
            return jnp.stack([dynamic, quadratures]).reshape((N_STATE,) + a_s.shape)
        dwk, aw = ride.derivatives(y[BLOCK:2 * BLOCK] / ride.SCALE, a_s)
        dwk = [ride.SCALE * d for d in dwk]
        w = t >= ride_start(p)
        win = lambda x: jnp.where(w, x, 0.0)
        aw2 = aw * aw
        windowed = jnp.stack([
            win(aw2), win(aw2 * aw2), win(a_s**2), win(ft), win(ft**2),
            win((ft_free > static_wheel_load(p)).astype(a_s.dtype)), win(jnp.abs(fa * (y[VS] - y[VU]))), zero,
        ])
        n = layout(static).n_state
        return jnp.stack([dynamic, jnp.stack(dwk), quadratures, windowed]).reshape((n,) + a_s.shape)

    return f


def sample_update(static: Static):
    """Zero-order-hold AFC: F^_d[k] = F_a[k-1] - M^ zs''(t_k), F_a[k] = Ka PD(t_k) + F^_d[k]."""

    def update(t, y, p: Params):
        fa, _, S = actuator(static, p, t, y)
        a_s = (S + fa) / sprung_mass(p)
        fhat = fa - y[MH] * a_s
        return y.at[HOLD].set(pd_force(p, y) + fhat)

    return update


def _outputs(static: Static, t, y, dy, p: Params) -> dict:
    """Every per-grid-point output by name (OBS). zs'' comes from the interpolant's derivative."""
    a_s = dy[VS]
    if static.controller == "afc" and static.loop == "ideal":
        fa = actuator(static, p, t, y)[0]
    else:  # the measured force, without the external-force terms that only `ideal` needs
        fa = _lagged(static, p, command(static, p, y), y)
    e = p.reference.height - y[ZS]
    out = dict(zs=y[ZS], zu=y[ZU], e=e, accel=a_s, fa=fa, mhat=y[MH],
               e_abs_after_2s=jnp.where(t >= 2.0, jnp.abs(e), 0.0), travel_abs=jnp.abs(y[ZS] - y[ZU]))
    # Running extremes are maxima only: a minimum as the max of -x, a peak as the max of |x|.
    out.update(zs_neg=-y[ZS], accel_abs=jnp.abs(a_s), fa_abs=jnp.abs(fa), mhat_neg=-y[MH])
    out["zr"] = road(static, p, t)  # traced, and dropped by XLA where unused
    if ride_on(static):
        out["ride_travel_abs"] = jnp.where(t >= ride_start(p), out["travel_abs"], 0.0)
    # The estimate the controller uses: the filter output, or the raw Eq. (1) value.
    out["fhat"] = y[Q] if static.loop == "filtered" else fa - y[MH] * a_s
    return out


def observe(static: Static):
    """Trajectory outputs on the save grid, in the order of OBS."""

    def obs(t, y, dy, p: Params):
        out = _outputs(static, t, y, dy, p)
        return jnp.stack([out[k] for k in OBS])

    return obs


def extreme_names(static: Static) -> tuple:
    """The outputs whose running max over the save grid the metrics need. Only these are
    evaluated per grid point in a sweep (the rest of OBS only for trajectories): the grid
    points are most of the recording cost (benchmarks/NOTES.md). At most 8, which XLA CPU
    fuses into one kernel with their arithmetic."""
    names = ("zs", "zs_neg", "accel_abs", "fa_abs", "e_abs_after_2s", "travel_abs")
    names += ("ride_travel_abs",) if ride_on(static) else ()
    return names + (("mhat", "mhat_neg") if static.controller == "afc" else ())


def extremes(static: Static):
    """Per-grid-point outputs whose running max is kept, in extreme_names() order."""

    def ex(t, y, dy, p: Params):
        out = _outputs(static, t, y, dy, p)
        return jnp.stack([out[k] for k in extreme_names(static)])

    return ex


def diverged(static: Static):
    """A runaway test: body travel, suspension travel or tyre deflection past its bound (p.bounds).
    A wheel that runs away from a body held near its reference shows in the last two only.
    The tyre deflection comes from f's tyre-force row (k_t (z_u - z_r), the integrand of FT),
    so the road is not evaluated again: doing so cost 5-13% of the loop (A/B, benchmarks/NOTES.md).
    Under a unilateral tyre that row is floored on the lift-off side, where the travel bound acts."""
    i_ft = layout(static).quad + FT

    def test(t, y, dy, p: Params):
        b = p.bounds
        return ((jnp.abs(y[ZS]) > b.body_travel) | (jnp.abs(y[ZS] - y[ZU]) > b.suspension_travel)
                | (jnp.abs(dy[i_ft]) > b.tyre_deflection * p.vehicle.kt))

    return test
