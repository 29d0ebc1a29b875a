"""A slow, plain-numpy reference of the paper's equations: the oracle for the C++ core.

Written from the paper (with the errata of docs/errata.md), independently of
the C++ code, and discretised the same way (semi-implicit Euler, derivatives
evaluated at the new state, all kernels, least squares or locally weighted
regression, one forcing term from one demo or several) so that the two must
agree to rounding.
"""

from __future__ import annotations

import numpy as np

ALPHA_X = -np.log(0.01)


def qmul(a, b):
    w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def qlog(q):
    v = q[1:]
    s = np.linalg.norm(v)
    if s == 0.0:
        return np.zeros(3) if q[0] >= 0 else np.array([np.pi, 0.0, 0.0])
    return np.arctan2(s, q[0]) * v / s


def qexp(v):
    r = np.linalg.norm(v)
    if r == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(r)], np.sin(r) * v / r])


def qerror(goal, q):
    return 2.0 * qlog(qmul(goal, qconj(q)))


def J_logQ(u):
    """Eq. (19) at log Q = u (any u), by its closed form."""
    r = np.linalg.norm(u)
    if r < 1e-8:
        J = np.zeros((4, 3))
        J[1:] = np.eye(3)
        return J
    n = u / r
    J = np.zeros((4, 3))
    J[0] = -np.sin(r) * n
    J[1:] = np.sin(r) / r * (np.eye(3) - np.outer(n, n)) + np.cos(r) * np.outer(n, n)
    return J


def J_Q(q):
    """Eq. (20) with the corrected sign."""
    v = q[1:]
    s = np.linalg.norm(v)
    if s < 1e-8:
        return np.hstack([np.zeros((3, 1)), np.eye(3)])
    t = np.arctan2(s, q[0])
    n = v / s
    return np.hstack([(-(np.sin(t) - t * np.cos(t)) / np.sin(t) ** 2 * n)[:, None], t / np.sin(t) * np.eye(3)])


def omega_from_edot(e, edot):
    """(16) and (21) with Q = exp(-e/2) Qg: omega = -vec(conj(P) J_logQ(P) edot), P = exp(e/2)."""
    P = qexp(0.5 * e)
    return -qmul(qconj(P), J_logQ(0.5 * e) @ edot)[1:]


def edot_from_omega(goal, q, omega):
    """(22): edot = -2 J_Q(P) (P dQ conj(Q)), dQ = 1/2 [0, omega] Q."""
    P = qmul(goal, qconj(q))
    return -J_Q(P) @ qmul(P, np.concatenate([[0.0], omega]))


def _d2exp(u, du, ddu):
    """d^2/dt^2 exp(u(t)) by differentiating exp twice (closed form, small-angle series)."""
    r = np.linalg.norm(u)
    if r < 1e-2:
        s, c2, c3 = 1 - r * r / 6 + r ** 4 / 120, -1 / 3 + r * r / 30 - r ** 4 / 840, 1 / 15 - r * r / 210
    else:
        s = np.sin(r) / r
        c2 = (np.cos(r) - s) / r ** 2
        c3 = -(s + 3 * c2) / r ** 2
    a = u @ du
    w = -s * (du @ du + u @ ddu) - c2 * a * a
    v = s * ddu + 2 * c2 * a * du + (c2 * (du @ du + u @ ddu) + c3 * a * a) * u
    return np.concatenate([[w], v])


def domega_from_eddot(e, edot, eddot):
    P = qexp(0.5 * e)
    return -2.0 * qmul(qconj(P), _d2exp(0.5 * e, 0.5 * edot, 0.5 * eddot))[1:]


def eddot_from_domega(e, edot, domega):
    M = np.column_stack([domega_from_eddot(e, np.zeros(3), np.eye(3)[c]) for c in range(3)])
    rest = domega_from_eddot(e, edot, np.zeros(3))
    return np.linalg.solve(M, domega - rest)


def gradient(t, y):
    """Second-order non-uniform central differences, first-order ends."""
    y = np.asarray(y, dtype=float)
    out = np.empty_like(y)
    out[0] = (y[1] - y[0]) / (t[1] - t[0])
    out[-1] = (y[-1] - y[-2]) / (t[-1] - t[-2])
    hp = (t[2:] - t[1:-1])[:, None]
    hm = (t[1:-1] - t[:-2])[:, None]
    out[1:-1] = (hm * (y[2:] - y[1:-1]) / hp + hp * (y[1:-1] - y[:-2]) / hm) / (hm + hp)
    return out


def angular_velocity(t, q):
    rates = np.array([qerror(q[k + 1], q[k]) / (t[k + 1] - t[k]) for k in range(len(t) - 1)])
    omega = np.empty((len(t), 3))
    omega[0], omega[-1] = rates[0], rates[-1]
    hp = (t[2:] - t[1:-1])[:, None]
    hm = (t[1:-1] - t[:-2])[:, None]
    omega[1:-1] = (hm * rates[1:] + hp * rates[:-1]) / (hm + hp)
    return omega


class Basis:
    def __init__(self, n, alpha_x=ALPHA_X):
        if n == 1:
            self.c, self.h = np.array([np.exp(-0.5 * alpha_x)]), np.array([1.0])
            return
        self.c = np.exp(-alpha_x * np.arange(n) / (n - 1))
        d = np.diff(self.c)
        self.h = np.append(1.0 / d ** 2, 1.0 / d[-1] ** 2)

    def psi(self, x):
        return np.exp(-self.h * (x - self.c) ** 2)

    def forcing(self, x, w):
        p = self.psi(x)
        return (p @ w) / p.sum() * x

    def fit_lwr(self, x, target, weight=None):
        weight = np.ones(len(x)) if weight is None else weight
        P = np.array([self.psi(xi) for xi in x]) * weight[:, None]  # (T, N)
        num = (P * x[:, None]).T @ target
        den = (P * x[:, None] ** 2).sum(axis=0)
        return num / den[:, None]

    def fit_ridge(self, x, target, ridge=1e-9, weight=None):
        weight = np.ones(len(x)) if weight is None else weight
        P = np.array([self.psi(xi) for xi in x])
        phi = P * (x / P.sum(axis=1))[:, None]
        normal = phi.T @ (weight[:, None] * phi)
        normal[np.diag_indices_from(normal)] += max(ridge, 1e-12 * normal.diagonal().max())
        return np.linalg.solve(normal, phi.T @ (weight[:, None] * target))

    def fit(self, x, target, regression, weight=None):
        return self.fit_lwr(x, target, weight) if regression == "lwr" else self.fit_ridge(x, target, weight=weight)


def demo_list(t, *series):
    """One demo (arrays) or several (lists of arrays), as lists of demos."""
    if isinstance(t, (list, tuple)):
        return [list(d) for d in zip(t, *series)]
    return [[t, *series]]


def learn(basis, parts, regression):
    """One forcing term from every demo's (x, forcing, displacement, mask):
    scaled only where every demo scales, each divided by its own displacement;
    several demos weighted by the inverse of the mean square residual of each
    one's own fit (relative to the largest, at most 1e12, mean weight 1)."""
    mask = np.logical_and.reduce([m for _, _, _, m in parts])
    xs = [x for x, _, _, _ in parts]
    targets = [f / np.where(mask, d, 1.0) for _, f, d, _ in parts]
    x, target = np.concatenate(xs), np.concatenate(targets)
    if len(parts) == 1:
        return basis.fit(x, target, regression), mask
    variance = []
    for x_i, f_i in zip(xs, targets):
        w_i = basis.fit(x_i, f_i, regression)
        residual = f_i - np.array([basis.forcing(xk, w_i) for xk in x_i])
        variance.append(np.mean(residual ** 2))
    largest = max(variance)
    per_demo = [largest / max(v, 1e-12 * largest) if largest > 0 else 1.0 for v in variance]
    weight = np.concatenate([np.full(len(x_i), w) for x_i, w in zip(xs, per_demo)])
    return basis.fit(x, target, regression, weight * len(weight) / weight.sum()), mask


MAX_STEP_RATIO = 0.1  # a step longer than this many time constants alpha_z / tau is split


def substeps(dt, rate):
    r = dt * rate
    return 1 if r <= MAX_STEP_RATIO else int(np.ceil(r / MAX_STEP_RATIO))


def unscaled_factor(run, trained, mask):
    """An unscaled component's factor: the run's size over the trained one's (scaled components), at most 1."""
    run2, trained2 = np.sum(run[mask] ** 2), np.sum(trained[mask] ** 2)
    return np.sqrt(run2 / trained2) if trained2 > 0 and run2 < trained2 else 1.0


def scaled_mask(displacement, samples, atol=1e-3, rtol=0.05):
    rng = samples.max(axis=0) - samples.min(axis=0)
    return np.abs(displacement) > np.maximum(atol, rtol * rng)


class OrientationReference:
    """Both formulations, fit and rollout, following the paper line by line
    (with qdmp's substeps: a step longer than 0.1 tau / alpha_z is split)."""

    def __init__(self, formulation, n_kernels=60, alpha_z=60.0, beta_z=15.0, alpha_x=ALPHA_X):
        self.formulation, self.az, self.bz, self.ax = formulation, alpha_z, beta_z, alpha_x
        self.basis = Basis(n_kernels, alpha_x)

    def fit(self, t, q, regression="ridge"):
        parts, starts = [], []
        for t_i, q_i in demo_list(t, q):
            parts.append(self._forcing(np.asarray(t_i, float), q_i))
            starts.append(self._start)
        self.w, self.mask = learn(self.basis, parts, regression)
        self.tau, self.q0, self.goal = starts[0]
        return self

    def _forcing(self, t, q):
        q = np.array(q, dtype=float)
        q /= np.linalg.norm(q, axis=1)[:, None]
        for k in range(1, len(q)):
            if q[k] @ q[k - 1] < 0:
                q[k] = -q[k]
        s = t - t[0]
        tau = s[-1]
        omega = angular_velocity(s, q)
        domega = gradient(s, omega)
        goal, q0 = q[-1], q[0]
        e = np.array([qerror(goal, qk) for qk in q])
        e0 = e[0]
        x = np.exp(-self.ax * s / tau)
        target = np.empty((len(t), 3))
        for k in range(len(t)):
            if self.formulation == "ude":  # (12)
                f = tau ** 2 * domega[k] - self.az * (self.bz * e[k] - tau * omega[k])
            else:  # corrected (23)
                de = edot_from_omega(goal, q[k], omega[k])
                dde = eddot_from_domega(e[k], de, domega[k])
                f = tau ** 2 * dde + self.az * (self.bz * e[k] + tau * de)
            target[k] = f
        self._start = (tau, q0, goal)
        return x, target, e0, scaled_mask(e0, e)

    def rollout(self, dt, duration, goal=None):
        goal = self.goal if goal is None else np.asarray(goal, float) / np.linalg.norm(goal)
        if goal @ self.goal < 0:
            goal = -goal
        tau, az, bz = self.tau, self.az, self.bz
        e0 = qerror(goal, self.q0)
        scale = np.where(self.mask, e0, unscaled_factor(e0, qerror(self.goal, self.q0), self.mask))
        n = int(np.floor(duration / dt + 1e-9)) + 1
        x, q = 1.0, self.q0.copy()
        e, z, eta = e0.copy(), np.zeros(3), np.zeros(3)
        out_q, out_w = np.empty((n, 4)), np.empty((n, 3))

        def evaluate():
            f = self.basis.forcing(x, self.w)
            if self.formulation == "ude":
                rate = (az * (bz * qerror(goal, q) - eta) + scale * f) / tau
                return rate, eta / tau
            rate = (-az * (bz * e + z) + scale * f) / tau
            return rate, omega_from_edot(e, z / tau)

        rate, w = evaluate()
        m = substeps(dt, az / tau)
        h = dt / m
        for k in range(n):
            if k > 0:
                for _ in range(m):
                    x *= np.exp(-self.ax / tau * h)
                    if self.formulation == "ude":
                        eta = eta + h * rate
                        q = qmul(qexp(0.5 * h * eta / tau), q)
                        q /= np.linalg.norm(q)
                    else:
                        z = z + h * rate
                        e = e + h * z / tau
                        q = qmul(qexp(-0.5 * e), goal)
                    rate, w = evaluate()
            out_q[k], out_w[k] = q, w
        return out_q, out_w


class PositionReference:
    def __init__(self, n_kernels=60, alpha_z=60.0, beta_z=15.0, alpha_x=ALPHA_X):
        self.az, self.bz, self.ax = alpha_z, beta_z, alpha_x
        self.basis = Basis(n_kernels, alpha_x)

    def fit(self, t, y, regression="ridge"):
        parts, starts = [], []
        for t_i, y_i in demo_list(t, y):
            t_i, y_i = np.asarray(t_i, float), np.asarray(y_i, float)
            s = t_i - t_i[0]
            tau = s[-1]
            yd = gradient(s, y_i)
            ydd = gradient(s, yd)
            y0, g = y_i[0], y_i[-1]
            x = np.exp(-self.ax * s / tau)
            forcing = tau ** 2 * ydd - self.az * (self.bz * (g - y_i) - tau * yd)  # (5)
            parts.append((x, forcing, g - y0, scaled_mask(g - y0, y_i)))
            starts.append((tau, y0, g))
        self.w, self.mask = learn(self.basis, parts, regression)
        self.tau, self.y0, self.goal = starts[0]
        return self

    def rollout(self, dt, duration, goal=None):
        goal = self.goal if goal is None else np.asarray(goal, float)
        tau = self.tau
        scale = np.where(self.mask, goal - self.y0, unscaled_factor(goal - self.y0, self.goal - self.y0, self.mask))
        n = int(np.floor(duration / dt + 1e-9)) + 1
        x, y, z = 1.0, self.y0.copy(), np.zeros_like(self.y0)
        out = np.empty((n, len(y)))
        rate = (self.az * (self.bz * (goal - y) - z) + scale * self.basis.forcing(x, self.w)) / tau
        m = substeps(dt, self.az / tau)
        h = dt / m
        for k in range(n):
            if k > 0:
                for _ in range(m):
                    x *= np.exp(-self.ax / tau * h)
                    z = z + h * rate
                    y = y + h * z / tau
                    rate = (self.az * (self.bz * (goal - y) - z) + scale * self.basis.forcing(x, self.w)) / tau
            out[k] = y
        return out
