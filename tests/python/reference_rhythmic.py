"""A slow, plain-numpy reference of the rhythmic DMPs: the oracle for the C++ core.

Written from the equations of docs/rhythmic.md, independently of the C++ code: von Mises kernels summed in
full, the cycle as a Fourier series fitted by least squares, the forcing term on a grid of phases, ridge
least squares for the weights, and the run by semi-implicit Euler at a fixed phase speed (no filter).
"""

from __future__ import annotations

import numpy as np

from reference import qerror, qexp, qmul

WIDTH = 2.5            # h = WIDTH * n_kernels
HARMONICS_PER_KERNEL = 0.25
GRID_PER_KERNEL = 16


def activations(phi, n):
    """The normalised von Mises activations (len(phi), n)."""
    centres = 2 * np.pi * np.arange(n) / n
    psi = np.exp(WIDTH * n * (np.cos(np.asarray(phi)[:, None] - centres[None, :]) - 1.0))
    return psi / psi.sum(axis=1, keepdims=True)


def forcing(phi, weights):
    return activations(np.atleast_1d(phi), weights.shape[0]) @ weights


def fourier_cycle(phi, values, harmonics):
    """(mean, cos, sin) coefficients of the least-squares Fourier series of values over phi."""
    columns = [np.ones_like(phi)]
    for h in range(1, harmonics + 1):
        columns += [np.cos(h * phi), np.sin(h * phi)]
    design = np.stack(columns, axis=1)
    c = np.linalg.lstsq(design, values, rcond=None)[0]
    return c[0], c[1::2], c[2::2]


def cycle_at(phi, mean, cos, sin):
    """The series and its first two derivatives in phi, each (len(phi), D)."""
    h = np.arange(1, cos.shape[0] + 1)[None, :]
    c, s = np.cos(h * phi[:, None]), np.sin(h * phi[:, None])
    y = mean + c @ cos + s @ sin
    dy = (h * c) @ sin - (h * s) @ cos
    ddy = -(h ** 2 * c) @ cos - (h ** 2 * s) @ sin
    return y, dy, ddy


def harmonics(n_kernels, t, period):
    per_cycle = (len(t) - 1) * period / (t[-1] - t[0])
    return int(np.clip(int(HARMONICS_PER_KERNEL * n_kernels), 1, max(1, int(per_cycle / 2.0) - 1)))


def fit_weights(phi_grid, targets, n_kernels, ridge=1e-9):
    a = activations(phi_grid, n_kernels)
    normal = a.T @ a
    normal[np.diag_indices(n_kernels)] += max(ridge, 1e-12 * normal.diagonal().max())
    return np.linalg.solve(normal, a.T @ targets)


def grid(n_kernels):
    m = GRID_PER_KERNEL * n_kernels
    return 2 * np.pi * np.arange(m) / m


def fit_position(t, y, period, n_kernels=50, alpha_z=10.0, beta_z=2.5):
    """(weights, anchor) of a rhythmic position DMP learned from one recording with a known period."""
    phi = (t - t[0]) * 2 * np.pi / period
    mean, cos, sin = fourier_cycle(phi, y, harmonics(n_kernels, t, period))
    g = grid(n_kernels)
    yc, dy, ddy = cycle_at(g, mean, cos, sin)
    targets = ddy - alpha_z * (beta_z * (mean - yc) - dy)
    return fit_weights(g, targets, n_kernels), mean


def rollout_position(weights, anchor, y0, period, dt, steps, alpha_z=10.0, beta_z=2.5):
    """Semi-implicit Euler from y0 at rest, phase 0: the runner's scheme with one substep."""
    tau = period / (2 * np.pi)
    y, z, phi = np.array(y0, float), np.zeros(len(y0)), 0.0
    out = [y.copy()]
    for _ in range(steps):
        zdot = (alpha_z * (beta_z * (anchor - y) - z) + forcing(phi, weights)[0]) / tau
        z = z + dt * zdot
        y = y + dt * z / tau
        phi = (phi + dt / tau) % (2 * np.pi)
        out.append(y.copy())
    return np.array(out)


def mean_orientation(q, w):
    mean = (w @ q) / np.linalg.norm(w @ q)
    for _ in range(50):
        step = sum(wk * qerror(qk if qk @ mean >= 0 else -qk, mean) for wk, qk in zip(w, q) if wk > 0)
        mean = qmul(qexp(0.5 * step), mean)
        mean /= np.linalg.norm(mean)
        if np.linalg.norm(step) < 1e-14:
            break
    return mean


def cycle_weights(t, period):
    end = t[0] + max(1.0, np.floor((t[-1] - t[0]) / period)) * period
    w = np.zeros(len(t))
    for k in range(len(t)):
        if t[k] > end + 1e-12:
            break
        w[k] = (0.5 * (t[k] - t[k - 1]) if k > 0 else 0.0) + (0.5 * (t[k + 1] - t[k]) if k + 1 < len(t) else 0.0)
    return w / w.sum()


def fit_orientation(t, q, period, n_kernels=50, alpha_z=10.0, beta_z=2.5):
    """(weights, anchor) of a rhythmic orientation DMP (error formulation) from one recording."""
    anchor = mean_orientation(q, cycle_weights(t, period))
    e = np.array([qerror(anchor, qk if qk @ anchor >= 0 else -qk) for qk in q])
    phi = (t - t[0]) * 2 * np.pi / period
    mean, cos, sin = fourier_cycle(phi, e, harmonics(n_kernels, t, period))
    g = grid(n_kernels)
    ec, de, dde = cycle_at(g, mean, cos, sin)
    targets = dde + alpha_z * (beta_z * ec + de)
    return fit_weights(g, targets, n_kernels), anchor


def rollout_orientation(weights, anchor, q0, period, dt, steps, alpha_z=10.0, beta_z=2.5):
    """Semi-implicit Euler on e from q0 at rest; Q = exp(-e / 2) * anchor."""
    tau = period / (2 * np.pi)
    q0 = q0 if q0 @ anchor >= 0 else -q0
    e, z, phi = qerror(anchor, q0), np.zeros(3), 0.0
    out = [qmul(qexp(-0.5 * e), anchor)]
    for _ in range(steps):
        zdot = (-alpha_z * (beta_z * e + z) + forcing(phi, weights)[0]) / tau
        z = z + dt * zdot
        e = e + dt * z / tau
        phi = (phi + dt / tau) % (2 * np.pi)
        out.append(qmul(qexp(-0.5 * e), anchor))
    return np.array(out)


__all__ = ["activations", "forcing", "fit_position", "rollout_position", "fit_orientation", "rollout_orientation"]
