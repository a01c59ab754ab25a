"""The quarter-car vector field and its controllers (MODEL.md sections 1-4, 8.3-8.4).

State vector (one lane), all from static equilibrium. The rows are per configuration
(layout()): a state exists only where the configuration has its dynamics, so a new controller's
states cost the others nothing.
  dynamic rows, always first: zs, vs (body, m and m/s), zu, vu (wheel), then as configured:
    q        `filtered` AFC: low-pass estimate of the disturbance, N
    hold     `sampled` AFC: held force command F_a[k], N; `pending`: F_a[k+1] under a one-sample delay
    mhat     AFC: estimated mass M^, kg
    fa       actuator output when a lag is compiled in, N
    integ    outer laws with integral action (controllers.LAWS): int e dt, m s
  padded with zero rows to a multiple of 8 (XLA CPU fuses a concatenate of at most 8 operands
  with the arithmetic that feeds it: +18% throughput over one-row stacks, benchmarks/NOTES.md);
  with ride metrics on (params.ride_on), 8 Wk filter states (ride.py), in the error norm;
  then the quadratures of the metrics (left out of the error norm), one row per integral of
  integrals.RUN (int e^2, int t|e|, int accel^2, int fa^2, int Ft, int Ft^2, int |e| over the last
  2 s), padded to a block; with ride metrics, one row per windowed integral of integrals.RIDE over
  [t_w, t_end] (int a_w^2, int a_w^4, int accel^2, int Ft, int Ft^2, lift-off time,
  int |F_a (vs - vu)|, int d, int d^2 with d = z_s - z_u), padded to blocks.
The paper's configuration (AFC, filtered, ILC) has the rows zs vs zu vu q mhat and 16 in all.
"""
from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from . import integrals, learning, ride, sensors
from .controllers import LAWS, Measured
from .params import Params, Static, _pytree, ride_on
from .roads import external_force, iso_coefficients, iso_table, road_height

ZS, VS, ZU, VU = range(4)  # the same rows in every configuration
BLOCK = 8
OBS = ("zs", "zu", "zr", "e", "accel", "fa", "mhat", "e_abs_after_2s", "travel_abs", "fhat")


class Layout(NamedTuple):
    n_state: int
    n_dynamic: int  # rows f, observe() and extremes() read; all in the error norm
    wk: int | None  # first Wk row
    quad: int  # first quadrature row
    ride: int | None  # first windowed ride quadrature row
    names: tuple  # the dynamic rows' names, in order (then zero padding)

    @property
    def error_mask(self):
        return tuple([True] * self.n_dynamic + [False] * (self.n_state - self.n_dynamic))

    def has(self, name: str) -> bool:
        return name in self.names

    def row(self, name: str) -> int:
        return self.names.index(name)

    def view(self, y) -> dict:
        """{name: y[row]} of the dynamic rows."""
        return {n: y[i] for i, n in enumerate(self.names)}


_AFC_LOOP_STATES = {"filtered": ("q",), "ideal": (), "sampled": ("hold",)}


def dynamic_names(static: Static) -> tuple:
    """The configuration's dynamic state rows. Unresolved automatic flags (None) compile in."""
    names = ["zs", "vs", "zu", "vu"]
    if static.afc:
        names += _AFC_LOOP_STATES[static.loop]
        names += ["pending"] if static.sampled and static.branches.has("delay") else []
        names.append("mhat")
    if static.law is not None:
        names += ["fa"] if static.branches.has("lag") else []
        names += list(LAWS[static.law].states)
    return tuple(names)


def layout(static: Static | None = None) -> Layout:
    """The state rows of a configuration: the ride blocks cost nothing where they are off."""
    static = Static() if static is None else static
    names = dynamic_names(static)
    nd = _rows(len(names))
    run = _rows(len(integrals.RUN))
    if ride_on(static):  # the Wk rows are dynamic (in the error norm), then the run and ride quadratures
        return Layout(nd + BLOCK + run + _rows(len(integrals.RIDE)), nd + BLOCK, nd, nd + BLOCK, nd + BLOCK + run, names)
    return Layout(nd + run, nd, None, nd, None, names)


def _rows(n: int) -> int:
    """n rows padded to whole blocks."""
    return -(-n // BLOCK) * BLOCK


def _blocks(rows: list, zero) -> list:
    """Rows padded with zeros to whole blocks, stacked per block."""
    rows = rows + [zero] * (-len(rows) % BLOCK)
    return [jnp.stack(rows[i:i + BLOCK]) for i in range(0, len(rows), BLOCK)]


N_STATE = layout().n_state  # the paper's configuration (AFC, filtered, ILC): 16
ERROR_MASK = layout().error_mask


@_pytree
class Prepared(Params):
    """Params plus what a solve computes once per lane, before the loop: the iso8608 road's
    table (roads.iso_table) or Clenshaw coefficients (roads.iso_coefficients), the sensor noise's (sensors.coefficients),
    what the outer law computes once per lane (the LQI gain and its solve's success), and under `mass: ilc-trial` the trial's
    M^_j(t) as spline coefficients (learning.coefficients); None where unused."""
    lines: object = None
    noise: object = None
    law_k: object = None  # what the outer law computes once per lane (controllers.Law.prepare)
    law_ok: object = None
    mhat_spline: object = None


def prepare(static: Static, p: Params, mhat_spline=None) -> Prepared:
    dtype = jnp.result_type(p.vehicle.ms0)
    lines = None
    if static.road == "iso8608":
        table = static.branches.road_table  # None (unresolved, a direct call): the line sum
        lines = (iso_table(p.disturbance.road, static.road_lines, table) if table
                 else iso_coefficients(p.disturbance.road, static.road_lines))
    channels = noise_channels(static)
    sampled = static.sampled
    noise = sensors.coefficients(p.sensors, dtype, channels) if channels and not sampled else None
    law = LAWS[static.law] if static.law is not None else None
    k, ok = law.prepare(p, dtype) if law is not None and law.prepare is not None else (None, None)
    if static.mass == "ilc-trial" and mhat_spline is None:  # trial 0 unless the trial loop says otherwise
        mhat_spline = learning.coefficients(learning.initial_knots(p, 2, dtype))
    return Prepared(**{f: getattr(p, f) for f in Params.__dataclass_fields__}, lines=lines, noise=noise,
                    law_k=k, law_ok=ok, mhat_spline=mhat_spline)


def noise_channels(static: Static) -> tuple:
    """The sensor channels whose noise is compiled in: those the configuration reads and
    Static.branches.noise names (the channels with a nonzero RMS somewhere in the batch; None: all)."""
    if not static.branches.has("sensors") or static.law is None:
        return ()
    noise = static.branches.noise
    return tuple(c for c in sensors.read_channels(static.afc) if noise is None or c in noise)


def _prepared(static: Static, p: Params) -> Prepared:
    """A vector field called directly with plain Params prepares them itself."""
    return p if isinstance(p, Prepared) else prepare(static, p)


def road(static: Static, p: Params, t):
    """z_r(t)."""
    return road_height(static.road, p.disturbance.road, t, _prepared(static, p).lines, static.road_lines)


def with_mass(static: Static, p: Params, t, st: dict) -> dict:
    """The state's view with M^ as the controller uses it: under `ilc-trial` the trial's fixed
    function M^_j(t) (clamped), otherwise the mhat row."""
    if static.mass != "ilc-trial" or "mhat" not in st:
        return st
    m = learning.evaluate(_prepared(static, p).mhat_spline, static.t_end, t)
    return {**st, "mhat": jnp.clip(m, p.afc.mass_min, p.afc.mass_max)}


def ride_start(p: Params):
    """t_w, the start of the ride window, s."""
    r = p.disturbance.road
    return r.onset + r.fade + p.ride.delay


def initial_state(p: Params, dtype, static: Static | None = None) -> jnp.ndarray:
    """Zero state (static equilibrium) with M^ = M^_0; shape (n_state,) + shape of the parameters."""
    lay = layout(static)
    y = jnp.zeros((lay.n_state,) + jnp.shape(p.afc.mass0), dtype)
    return y.at[lay.row("mhat")].set(p.afc.mass0) if lay.has("mhat") else y


def sprung_mass(p: Params):
    return p.vehicle.ms0 + p.vehicle.payload


def inputs(static: Static, p: Params, t):
    """u = (z_r, F_d): the road height and the external force at t, the vector field's inputs."""
    return road(static, p, t), external_force(p.disturbance, t)


def body_forces(static: Static, p: Params, fd, y):
    """S: every force on the body except the actuator's, N (upward positive). y: the state's view (Layout.view)."""
    v = p.vehicle
    s = v.ks * (y["zu"] - y["zs"]) + v.c * (y["vu"] - y["vs"])
    if static.branches.has("stops"):  # None (not resolved from a batch): compiled in, as lag
        s = s + stop_force(p, y)
    return s - fd - v.payload_weight * v.payload * v.g


def stop_force(p: Params, y):
    """Bump stops: a stiff spring beyond |z_s - z_u| > gap, on the body (upward positive)."""
    d = y["zs"] - y["zu"]
    gap = p.stops.gap
    return -p.stops.k * (d - jnp.clip(d, -gap, gap))


def static_wheel_load(p: Params):
    """(m_s0 + m_u) g: the nominal tyre contact force, the unilateral tyre's floor; payload and
    constant force act through the tyre deflection, since displacements are from the nominal
    equilibrium (MODEL.md 8.2). The tyre loads are normalised by wheel_load (F_st) instead."""
    return (p.vehicle.ms0 + p.vehicle.mu) * p.vehicle.g


def wheel_load(p: Params):
    """F_st = (m_s0 + m_p w_p + m_u) g + F_c (docs/MODEL.md 8.2, 9.1): the tyre's static contact force
    with the payload's weight and the constant force, which the tyre carries too; the normaliser of
    every tyre load (tyre_load_rms, ride_tyre_load_rms, the spectral and envelope tyre loads)."""
    v, c = p.vehicle, p.disturbance.constant
    return (v.ms0 + v.payload * v.payload_weight + v.mu) * v.g + c.on * c.force


def tyre_force(static: Static, p: Params, y, zr):
    """(k_t (z_u - z_r) as the wheel feels it, the unfloored value): the tyre's force on the
    wheel is minus the first. A unilateral tyre cannot pull: the contact force
    F0 - k_t (z_u - z_r) is floored at 0."""
    ft = p.vehicle.kt * (y["zu"] - zr)
    if not static.branches.has("unilateral"):
        return ft, ft
    return jnp.where(p.tyre.unilateral > 0, jnp.minimum(ft, static_wheel_load(p)), ft), ft


# Branches.lag / saturation / sensors / slew False: no scenario of the batch uses them, so those
# branches are left out of the program. Same results; the lag alone measured +7%, mostly because
# the recorded F_a then needs no interpolated lag state (benchmarks/NOTES.md).
def _saturate(static: Static, p: Params, u):
    return jnp.clip(u, -p.actuator.f_max, p.actuator.f_max) if static.branches.has("saturation") else u


def _noise(static: Static, p: Params, t):
    """Continuous-loop sensor noise at t, or None (no sensor errors compiled, or the sampled loop,
    whose noise is drawn per sample in sample_update)."""
    p = _prepared(static, p)
    return None if p.noise is None else sensors.continuous(p.noise, t)


def measure(static: Static, p: Params, st: dict, noise) -> Measured:
    """The outer law's inputs: z_s and z_s' with the position and velocity sensor errors."""
    zs, vs = st["zs"], st["vs"]
    if static.branches.has("sensors"):
        s = p.sensors
        noise = noise or {}
        zs = zs + s.position_bias + noise.get("position", 0.0)
        vs = vs + s.velocity_bias + noise.get("velocity", 0.0)
    road_seen = (st["zr"], st["road_int"]) if "road_int" in st else ()  # with_road put z_r in st
    return Measured(p.reference.height - zs, -vs, st["zu"], st["vu"], st.get("integ", 0.0), *road_seen)


def with_road(st: dict, zr) -> dict:
    """The state's view with z_r beside it where the law sees the road (a `road_int` state):
    zr is a function of nothing, called only then, so other programs do not evaluate the road."""
    return {**st, "zr": zr()} if "road_int" in st else st


def estimate(static: Static, p: Params, fa, a_s, mhat, noise):
    """AFC's raw disturbance estimate F_m - M^ a_m (paper Eq. 1) from the sensor readings."""
    if not static.branches.has("sensors"):
        return fa - mhat * a_s
    s, noise = p.sensors, noise or {}
    f_m = (1 + s.force_scale) * fa + s.force_bias + noise.get("force", 0.0)
    a_m = (1 + s.accel_scale) * a_s + s.accel_bias + noise.get("accel", 0.0)
    return f_m - mhat * a_m


def outer(static: Static, p: Params, st: dict, noise):
    """The outer law's force; 0 for the passive car."""
    if static.law is None:
        return jnp.zeros_like(st["zs"])
    return LAWS[static.law].force(_prepared(static, p), measure(static, p, st, noise))


def command(static: Static, p: Params, st: dict, noise):
    """The force command of every controller but the `ideal` AFC loop (which needs S)."""
    if not static.afc:
        return outer(static, p, st, noise)
    if static.loop == "filtered":
        return outer(static, p, st, noise) + st["q"]
    return st["hold"]  # sampled: the held command


def actuator(static: Static, p: Params, fd, st: dict, noise):
    """(F_a measured, saturated command into the lag, unsaturated command, body force sum S)."""
    S = body_forces(static, p, fd, st)
    if static.afc and static.loop == "ideal":  # solve the algebraic loop: M^ zs'' = F_outer
        fa = (sprung_mass(p) / st["mhat"]) * outer(static, p, st, noise) - S
        return fa, jnp.zeros_like(S), fa, S
    u = command(static, p, st, noise)
    usat = _saturate(static, p, u)
    fa = jnp.where(p.actuator.tau > 0, st["fa"], usat) if "fa" in st else usat
    return fa, usat, u, S


def _lag_rate(static: Static, p: Params, usat, fa):
    tau = jnp.where(p.actuator.tau > 0, p.actuator.tau, 1.0)
    rate = (usat - fa) / tau
    if static.branches.has("slew"):
        rate = jnp.clip(rate, -p.actuator.slew, p.actuator.slew)
    return jnp.where(p.actuator.tau > 0, rate, 0.0)


def _integral_rate(static: Static, p: Params, m: Measured, u):
    """d/dt int e = e, stopped while the command is clipped and e would drive it further (anti-windup)."""
    if not static.branches.has("saturation"):
        return m.e
    push = LAWS[static.law].integral_gain(_prepared(static, p)) * m.e * u > 0
    return jnp.where((p.gains.antiwindup > 0) & (jnp.abs(u) > p.actuator.f_max) & push, 0.0, m.e)


def _mass_rate(p: Params, m: Measured, mhat):
    dm = p.gains.A * m.e + p.gains.B * m.de
    dm = jnp.where((mhat <= p.afc.mass_min) & (dm < 0), 0.0, dm)
    return jnp.where((mhat >= p.afc.mass_max) & (dm > 0), 0.0, dm)


def vector_field(static: Static):
    """f(t, y, p), the inputs evaluated at t: what the integrator solves."""
    f_u = vector_field_inputs(static)
    return lambda t, y, p: f_u(t, y, inputs(static, p, t), p)


def vector_field_inputs(static: Static):
    """f(t, y, u, p) with the inputs u = (z_r, F_d) explicit: the same vector field, which
    afcjax.linear differentiates in y and u (docs/MODEL.md 8.5). t still sets the noise and the
    metric windows."""
    lay = layout(static)

    def f(t, y, u_in, p: Params):
        zr, fd = u_in
        v = p.vehicle
        st = with_road(with_mass(static, p, t, lay.view(y)), lambda: zr)
        m_s = sprung_mass(p)
        noise = _noise(static, p, t)
        fa, usat, u, S = actuator(static, p, fd, st, noise)
        ft, ft_free = tyre_force(static, p, st, zr)
        a_s = (S + fa) / m_s
        wheel = -ft - v.ks * (y[ZU] - y[ZS]) - v.c * (y[VU] - y[VS]) - fa
        a_u = (wheel - stop_force(p, st) if static.branches.has("stops") else wheel) / v.mu
        e = p.reference.height - y[ZS]
        d = {"zs": y[VS], "vs": a_s, "zu": y[VU], "vu": a_u}
        if lay.has("q"):
            d["q"] = (estimate(static, p, fa, a_s, st["mhat"], noise) - st["q"]) / p.afc.tau_f
        m = measure(static, p, st, noise) if (lay.has("integ") or static.mass == "ilc") else None
        if lay.has("mhat") and static.mass == "ilc":
            d["mhat"] = _mass_rate(p, m, st["mhat"])
        if lay.has("fa"):
            d["fa"] = _lag_rate(static, p, usat, st["fa"])
        if lay.has("integ"):
            d["integ"] = _integral_rate(static, p, m, u)
        if lay.has("road_int"):
            d["road_int"] = zr
        zero = jnp.zeros_like(a_s)
        blocks = _blocks([d.get(n, zero) for n in lay.names], zero)
        sig = integrals.Signals(t, e, a_s, fa, ft, (ft_free > static_wheel_load(p)).astype(a_s.dtype),
                                y[ZS] - y[ZU], y[VS] - y[VU], static.t_end)
        if ride_on(static):
            dwk, aw = ride.derivatives(y[lay.wk:lay.wk + BLOCK] / ride.SCALE, a_s)
            blocks.append(jnp.stack([ride.SCALE * x for x in dwk]))
        blocks += _blocks([i.integrand(sig) for i in integrals.RUN], zero)
        if ride_on(static):
            w = t >= ride_start(p)
            ride_sig = sig._replace(aw2=aw * aw)
            blocks += _blocks([jnp.where(w, i.integrand(ride_sig), 0.0) for i in integrals.RIDE], zero)
        return jnp.stack(blocks).reshape((lay.n_state,) + a_s.shape)

    return f


def sample_update(static: Static):
    """Zero-order-hold AFC: F^_d[k] = F_m[k-1] - M^ a_m(t_k), F_a[k] = F_outer(t_k) + F^_d[k], held
    from t_k, or from t_{k+1} under a one-sample delay (afc.delay = 1)."""
    lay = layout(static)

    def update(t, y, p: Params):
        st = with_road(with_mass(static, p, t, lay.view(y)), lambda: road(static, p, t))
        noise = None
        if noise_channels(static):
            noise = sensors.sampled(p.sensors, jnp.round(t / p.afc.Ts), noise_channels(static))
        fa, _, _, S = actuator(static, p, external_force(p.disturbance, t), st, None)
        a_s = (S + fa) / sprung_mass(p)
        new = outer(static, p, st, noise) + estimate(static, p, fa, a_s, st["mhat"], noise)
        if not lay.has("pending"):
            return y.at[lay.row("hold")].set(new)
        held = jnp.where(p.afc.delay > 0, st["pending"], new)
        return y.at[lay.row("hold")].set(held).at[lay.row("pending")].set(new)

    return update


def _outputs(static: Static, t, y, dy, p: Params) -> dict:
    """Every per-grid-point output by name (OBS). zs'' comes from the interpolant's derivative."""
    lay = layout(static)
    st = with_road(with_mass(static, p, t, lay.view(y)), lambda: road(static, p, t))
    a_s = dy[VS]
    if static.afc and static.loop == "ideal":
        fa = actuator(static, p, external_force(p.disturbance, t), st, _noise(static, p, t))[0]
    else:  # the measured force, without the external-force terms that only `ideal` needs
        u = _saturate(static, p, command(static, p, st, _noise(static, p, t)))
        fa = jnp.where(p.actuator.tau > 0, st["fa"], u) if "fa" in st else u
    e = p.reference.height - y[ZS]
    mhat = st["mhat"] if lay.has("mhat") else jnp.broadcast_to(p.afc.mass0, jnp.shape(a_s)).astype(a_s.dtype)
    out = dict(zs=y[ZS], zu=y[ZU], e=e, accel=a_s, fa=fa, mhat=mhat,
               e_abs_after_2s=jnp.where(t >= 2.0, jnp.abs(e), 0.0), travel_abs=jnp.abs(y[ZS] - y[ZU]))
    # Running extremes are maxima only: a minimum as the max of -x, a peak as the max of |x|.
    out.update(zs_neg=-y[ZS], accel_abs=jnp.abs(a_s), fa_abs=jnp.abs(fa), mhat_neg=-mhat)
    out["zr"] = road(static, p, t)  # traced, and dropped by XLA where unused
    if ride_on(static):
        out["ride_travel_abs"] = jnp.where(t >= ride_start(p), out["travel_abs"], 0.0)
    # The estimate the controller uses: the filter output, or the raw Eq. (1) value.
    out["fhat"] = st["q"] if lay.has("q") else fa - mhat * a_s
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
    points are most of the recording cost (benchmarks/NOTES.md). Six to nine (AFC with ride
    metrics), which XLA CPU fuses into one kernel with their arithmetic."""
    names = ("zs", "zs_neg", "accel_abs", "fa_abs", "e_abs_after_2s", "travel_abs")
    names += ("ride_travel_abs",) if ride_on(static) else ()
    return names + (("mhat", "mhat_neg") if static.afc else ())


def extremes(static: Static):
    """Per-grid-point outputs whose running max is kept, in extreme_names() order."""

    def ex(t, y, dy, p: Params):
        out = _outputs(static, t, y, dy, p)
        return jnp.stack([out[k] for k in extreme_names(static)])

    return ex


def diverged(static: Static):
    """A runaway test: body travel, suspension travel or tyre deflection past its bound (p.bounds).
    A wheel that runs away from a body held near its reference shows in the last two only.
    The tyre deflection comes from f's tyre-force row (k_t (z_u - z_r), the integrand of `ft`),
    so the road is not evaluated again: doing so cost 5-13% of the loop (A/B, benchmarks/NOTES.md).
    Under a unilateral tyre that row is floored on the lift-off side, where the travel bound acts."""
    i_ft = layout(static).quad + integrals.RUN_ROW["ft"]

    def test(t, y, dy, p: Params):
        b = p.bounds
        return ((jnp.abs(y[ZS]) > b.body_travel) | (jnp.abs(y[ZS] - y[ZU]) > b.suspension_travel)
                | (jnp.abs(dy[i_ft]) > b.tyre_deflection * p.vehicle.kt))

    return test
