"""Independent numpy/scipy reference for the LQ envelope of the quarter car (MODEL.md 9.2).

This helper module (not a test file) builds, from the written specification only and without
importing or reading any ``afcjax`` code, the following:

* the quarter car with an ideal force ``u`` between body and wheel (it replaces the spring and
  damper), ``m_s z_s'' = u`` and ``m_u z_u'' = k_t (z_r - z_u) - u``;
* the ``rational`` road (MODEL.md 9.1): ``z_r = s / (s^2 + sqrt(2) w_c s + w_c^2) xi`` with
  ``w_c = 2 pi n_c v``, ``n_c = 0.0123`` cycles/m and white ``xi`` of intensity
  ``W = 2 pi^2 n0^2 G_d(n0) v``, ``n0 = 0.1`` cycles/m, realised as states ``(r1, r2)`` with
  ``r1' = r2``, ``r2' = -w_c^2 r1 - sqrt(2) w_c r2 + xi`` and ``z_r = r2``;
* the state ``x = (z_s - z_u, z_s', z_u - z_r, z_u', r1, r2)`` (in this order) and the stationary
  LQ problem ``J = E[z_s''^2] + rho_t E[(k_t (z_u - z_r) / F_st)^2] + rho_d E[(z_s - z_u)^2]``,
  ``z_s'' = u / m_s``, solved with ``scipy.linalg.solve_continuous_are``
  (``Q = diag(rho_d, 0, rho_t (k_t/F_st)^2, 0, 0, 0)``, ``R = 1 / m_s^2``, ``u = -K x``),
  ``J* = trace(P G W G^T)``, and the closed-loop RMS values from
  ``scipy.linalg.solve_continuous_lyapunov``;
* optionally the eps-regularised comfort problem: ``a_w`` is ``z_s''`` through the ISO 2631-1 Wk
  weighting (four biquads in series, 8 states, D = 0), and
  ``J_eps = E[a_w^2] + eps E[z_s''^2] + rho_t E[...] + rho_d E[...]``.

``F_st = (ms0 + payload * payload_weight + mu) g + fc`` is the static wheel load.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig

N_C = 0.0123  # road cut-on, cycles/m
N0 = 0.1  # ISO 8608 reference spatial frequency, cycles/m


def _w(f):
    return 2.0 * np.pi * f


# ISO 2631-1 Wk stages, in cascade order: (w, Q, n0, n1, n2) for
# H(s) = (n2 s^2 + n1 w s + n0 w^2) / (s^2 + (w/Q) s + w^2).
WK_STAGES = (
    (_w(0.4), 1.0 / np.sqrt(2.0), 0.0, 0.0, 1.0),  # high pass (band limit)
    (_w(100.0), 1.0 / np.sqrt(2.0), 1.0, 0.0, 0.0),  # low pass (band limit)
    (_w(12.5), 0.63, 1.0, _w(12.5) / _w(12.5), 0.0),  # acceleration-velocity transition
    (_w(3.35), 0.91, (_w(2.37) / _w(3.35)) ** 2, _w(2.37) / (_w(3.35) * 0.91), 1.0),  # upward step
)


def wk_state_space():
    """State space (A, B, C, D) of the Wk weighting: each stage by tf2ss (second state scaled by
    the stage's w), then in series (stage i+1 driven by the output of stage i)."""
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.ones((1, 1))
    for w, q, n0, n1, n2 in WK_STAGES:
        num = np.trim_zeros(np.array([n2, n1 * w, n0 * w * w]), "f")  # avoid tf2ss warnings
        a2, b2, c2, d2 = ssig.tf2ss(num, [1.0, w / q, w * w])
        # rescale the second (position-like) state by w: A = [[-w/Q, -w], [w, 0]], well scaled
        t = np.array([1.0, w])
        a2 = a2 * t[:, None] / t[None, :]
        b2 = b2 * t[:, None]
        c2 = c2 / t[None, :]
        n_a, n_b = A.shape[0], a2.shape[0]
        A = np.block([[A, np.zeros((n_a, n_b))], [b2 @ C, a2]])
        B = np.vstack([B, b2 @ D])
        C = np.hstack([d2 @ C, c2])
        D = d2 @ D
    assert abs(D[0, 0]) == 0.0
    return A, B, C, D


def wk_gain(f):
    """|Wk(j 2 pi f)| from the product of the biquads (for checks)."""
    s = 1j * _w(np.asarray(f, dtype=float))
    h = np.ones_like(s)
    for w, q, n0, n1, n2 in WK_STAGES:
        h = h * (n2 * s * s + n1 * w * s + n0 * w * w) / (s * s + (w / q) * s + w * w)
    return np.abs(h)


def plant(*, ms0=290.0, payload=0.0, mu=59.0, kt=250000.0, g=9.81, payload_weight=1.0,
          fc=3500.0, gd0=256e-6, speed=20.0):
    """Return A (6x6), B (6,), G (6,), W (scalar), m_s, F_st for the 6-state plant."""
    ms = ms0 + payload
    fst = (ms0 + payload * payload_weight + mu) * g + fc
    wc = _w(N_C * speed)
    W = 2.0 * np.pi ** 2 * N0 ** 2 * gd0 * speed
    s2 = np.sqrt(2.0)
    A = np.zeros((6, 6))
    # x = (z_s - z_u, z_s', z_u - z_r, z_u', r1, r2)
    A[0, 1], A[0, 3] = 1.0, -1.0
    # d/dt(z_u - z_r) = z_u' - r2'
    A[2, 3] = 1.0
    A[2, 4], A[2, 5] = wc ** 2, s2 * wc
    A[3, 2] = -kt / mu
    A[4, 5] = 1.0
    A[5, 4], A[5, 5] = -wc ** 2, -s2 * wc
    B = np.array([0.0, 1.0 / ms, 0.0, -1.0 / mu, 0.0, 0.0])
    G = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 1.0])
    return A, B, G, W, ms, fst


def road_variance(*, gd0=256e-6, speed=20.0):
    """(rational-road Lyapunov variance of z_r, ISO band integral of gd0 (n/n0)^-2)."""
    wc = _w(N_C * speed)
    W = 2.0 * np.pi ** 2 * N0 ** 2 * gd0 * speed
    Ar = np.array([[0.0, 1.0], [-wc ** 2, -np.sqrt(2.0) * wc]])
    gr = np.array([[0.0], [1.0]])
    X = sla.solve_continuous_lyapunov(Ar, -W * (gr @ gr.T))
    n1, n2 = 2.83 / 256.0, 2.83
    band = gd0 * N0 ** 2 * (1.0 / n1 - 1.0 / n2)
    return X[1, 1], band


def _lyap(A, C, refine=2):
    """X with A X + X A^T + C = 0: scipy's Bartels-Stewart plus iterative refinement steps."""
    X = sla.solve_continuous_lyapunov(A, -C)
    for _ in range(refine):
        X = X + sla.solve_continuous_lyapunov(A, -(A @ X + X @ A.T + C))
    return 0.5 * (X + X.T)


def _lqr(A, B, Q, R, G, W, newton_steps=2):
    """Solve the stationary LQ problem; return K, P, X (closed-loop covariance), J*, diagnostics.

    At rho_t = 0 the optimal loop leaves the wheel hop almost undamped (damping ratio ~1e-4), and
    the Riccati and Lyapunov solutions are ill-conditioned. So the states are first scaled by the
    (power-of-2, hence exact) diagonal balancing of A, the CARE is solved by
    scipy.linalg.solve_continuous_are, its P is refined by Newton-Kleinman steps, and every
    Lyapunov solve gets iterative-refinement steps; trace(P G W G^T) and trace((Q + K^T R K) X)
    then agree to ~1e-14 (without the refinements, only to ~1e-7 at rho_t = 0 with Wk).
    """
    _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
    t = 1.0 / sc  # xs = diag(t) x
    As = A * t[:, None] / t[None, :]
    Bs = (B * t).reshape(-1, 1)
    Gs = (G * t).reshape(-1, 1)
    Qs = Q / t[:, None] / t[None, :]
    Rm = np.array([[R]])
    P = sla.solve_continuous_are(As, Bs, Qs, Rm)
    P = 0.5 * (P + P.T)
    K = (Bs.T @ P / R).ravel()
    for _ in range(newton_steps):
        Acl = As - Bs @ K[None, :]
        P = _lyap(Acl.T, Qs + R * np.outer(K, K))
        K = (Bs.T @ P / R).ravel()
    res = As.T @ P + P @ As - P @ Bs @ Bs.T @ P / R + Qs
    care_rel = np.max(np.abs(res)) / max(np.max(np.abs(Qs)), np.max(np.abs(As.T @ P)), 1e-300)
    Acl = As - Bs @ K[None, :]
    eig = np.linalg.eigvals(Acl)
    assert np.all(eig.real < 0.0), "closed loop not stable"
    GWG = W * (Gs @ Gs.T)
    X = _lyap(Acl, GWG)
    J = float(np.trace(P @ GWG))
    # back to the original coordinates: u = -K_s xs = -(K_s diag(t)) x
    K = K * t
    P = P * t[:, None] * t[None, :]
    X = X / t[:, None] / t[None, :]
    return K, P, X, J, care_rel, float(np.max(eig.real))


def lq_reference(rho_tyre: float, rho_travel: float, *, ms0=290.0, payload=0.0, mu=59.0,
                 kt=250000.0, g=9.81, payload_weight=1.0, fc=3500.0, gd0=256e-6, speed=20.0,
                 eps=None) -> dict:
    """LQ envelope point at (rho_t, rho_d) on the rational road.

    Returns a dict with ``accel_rms`` (m/s^2), ``tyre_load_rms`` (dimensionless, k_t (z_u - z_r)
    / F_st), ``travel_rms`` (m), ``J`` (the optimal stationary cost trace(P G W G^T)) and ``K``
    (gain, ``u = -K x``, x = (z_s - z_u, z_s', z_u - z_r, z_u', r1, r2)); diagnostics
    ``care_residual`` (relative) and ``max_real_eig`` (closed loop).

    With ``eps`` (e.g. 1e-3), also the eps-regularised comfort problem
    J_eps = E[a_w^2] + eps E[z_s''^2] + rho_t E[tyre^2] + rho_d E[travel^2]: ``aw`` (RMS of a_w in
    its optimal closed loop), ``J_eps``, ``K_eps`` (14 entries: the 6 plant states, then the 8 Wk
    states of ``wk_state_space()``; the last 8 entries depend on that particular realisation of
    Wk, only the first 6 and the RMS values / cost are realisation independent), and
    ``accel_rms_eps``, ``tyre_load_rms_eps``, ``travel_rms_eps`` of that loop.
    """
    if not rho_travel > 0.0:
        raise ValueError("rho_travel must be > 0 (the body-offset mode is undetectable at 0)")
    if rho_tyre < 0.0:
        raise ValueError("rho_tyre must be >= 0")
    A, B, G, W, ms, fst = plant(ms0=ms0, payload=payload, mu=mu, kt=kt, g=g,
                                payload_weight=payload_weight, fc=fc, gd0=gd0, speed=speed)
    ct = kt / fst
    Q = np.diag([rho_travel, 0.0, rho_tyre * ct ** 2, 0.0, 0.0, 0.0])
    R = 1.0 / ms ** 2
    K, P, X, J, care_rel, maxeig = _lqr(A, B, Q, R, G, W)
    accel_ms = float(K @ X @ K) / ms ** 2
    tyre_ms = ct ** 2 * X[2, 2]
    travel_ms = X[0, 0]
    Jsum = accel_ms + rho_tyre * tyre_ms + rho_travel * travel_ms
    assert abs(J - Jsum) <= 1e-9 * abs(J), (J, Jsum)
    out = dict(accel_rms=float(np.sqrt(accel_ms)), tyre_load_rms=float(np.sqrt(tyre_ms)),
               travel_rms=float(np.sqrt(travel_ms)), J=J, K=K, care_residual=care_rel,
               max_real_eig=maxeig)
    if eps is not None:
        Aw, Bw, Cw, _ = wk_state_space()
        nw = Aw.shape[0]
        Aa = np.block([[A, np.zeros((6, nw))],
                       [np.zeros((nw, 6)), Aw]])
        # Wk is driven by z_s'' = u / m_s
        Ba = np.concatenate([B, Bw.ravel() / ms])
        Ga = np.concatenate([G, np.zeros(nw)])
        Qa = np.zeros((6 + nw, 6 + nw))
        Qa[:6, :6] = Q
        Qa[6:, 6:] = Cw.T @ Cw
        Re = eps / ms ** 2
        Ke, Pe, Xe, Je, care_e, maxeig_e = _lqr(Aa, Ba, Qa, Re, Ga, W)
        aw_ms = (Cw @ Xe[6:, 6:] @ Cw.T).item()
        acc_e = float(Ke @ Xe @ Ke) / ms ** 2
        tyre_e = ct ** 2 * Xe[2, 2]
        trav_e = Xe[0, 0]
        Jes = aw_ms + eps * acc_e + rho_tyre * tyre_e + rho_travel * trav_e
        assert abs(Je - Jes) <= 1e-9 * abs(Je), (Je, Jes)
        out.update(aw=float(np.sqrt(aw_ms)), J_eps=Je, K_eps=Ke,
                   accel_rms_eps=float(np.sqrt(acc_e)), tyre_load_rms_eps=float(np.sqrt(tyre_e)),
                   travel_rms_eps=float(np.sqrt(trav_e)),
                   care_residual_eps=care_e, max_real_eig_eps=maxeig_e)
    return out
