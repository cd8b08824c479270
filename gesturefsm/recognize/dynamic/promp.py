"""Probabilistic movement primitives (Paraschos et al. 2013; thesis algorithm 3.1).

A demonstration y (L samples x D channels) is y = Psi w + noise, with Psi the
(L, K) matrix of normalised Gaussian basis functions over the phase z in [0, 1]
and w (K x D) its weights, found by ridge regression. A gesture's ProMP is the
Gaussian over the weights of its demonstrations: mean mu_w and covariance
Sigma_w. From it we can sample trajectories, condition on a via-point, take the
mean trajectory (the thesis's template) and, which the thesis did not use, score a
new trajectory by its log-likelihood under each gesture's ProMP.

Covariance: with 8-24 demonstrations per gesture in K*D (~300) dimensions a
per-gesture covariance is singular, and measured on held-out users it generalises
badly (69%). ``ProMPSet`` therefore shrinks each gesture's covariance towards one
pooled over all gestures (``pool``) and towards its diagonal (``shrink``), as in
regularised discriminant analysis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def basis(length: int, k: int, width: float | None = None) -> np.ndarray:
    """(length, k) normalised Gaussian bases, centres spread over [-0.1, 1.1] of the phase."""
    z = np.linspace(0.0, 1.0, length)
    c = np.linspace(-0.1, 1.1, k)
    h = width if width is not None else (c[1] - c[0]) ** 2
    phi = np.exp(-((z[:, None] - c[None]) ** 2) / (2 * h))
    return phi / phi.sum(1, keepdims=True)


def fit_weights(y: np.ndarray, psi: np.ndarray, ridge: float = 1e-6) -> np.ndarray:
    """Ridge regression of each demonstration's weights: (N, L, D) -> (N, K*D), channel-major."""
    k = psi.shape[1]
    proj = np.linalg.solve(psi.T @ psi + ridge * np.eye(k), psi.T)  # (K, L)
    w = np.einsum("kl,nld->ndk", proj, np.asarray(y, float))
    return w.reshape(len(y), -1)


@dataclass
class ProMP:
    """One gesture's Gaussian over weights ``mean`` (K*D,), ``cov`` (K*D, K*D)."""

    mean: np.ndarray
    cov: np.ndarray
    k: int
    channels: int

    def trajectory(self, psi: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Weights (K*D,) -> trajectory (L, D)."""
        return psi @ w.reshape(self.channels, self.k).T

    def mean_trajectory(self, psi: np.ndarray) -> np.ndarray:
        """The mean trajectory (L, D) over bases ``psi`` (L, K)."""
        return self.trajectory(psi, self.mean)

    def sample(self, psi: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` trajectories (n, L, D) with weights drawn from the ProMP's Gaussian."""
        ws = rng.multivariate_normal(self.mean, self.cov, size=n, method="cholesky")
        return np.array([self.trajectory(psi, w) for w in ws])

    def condition(self, psi: np.ndarray, phase_index: int, y: np.ndarray, noise: float = 1e-4) -> "ProMP":
        """The ProMP given that the trajectory passes through ``y`` (D,) at sample ``phase_index``."""
        h = np.kron(np.eye(self.channels), psi[phase_index][None])  # (D, K*D)
        s = h @ self.cov @ h.T + noise * np.eye(self.channels)
        gain = self.cov @ h.T @ np.linalg.inv(s)
        mean = self.mean + gain @ (y - h @ self.mean)
        cov = self.cov - gain @ h @ self.cov
        return ProMP(mean, (cov + cov.T) / 2, self.k, self.channels)


@dataclass
class ProMPSet:
    """One ProMP per class, with shrunk covariances, scoring weights by log-likelihood."""

    classes: list[str]
    promps: list[ProMP]
    psi: np.ndarray
    ridge: float
    _chol: list[np.ndarray]
    _logdet: np.ndarray

    @classmethod
    def fit(
        cls,
        series: np.ndarray,
        labels: list[str],
        k: int = 12,
        ridge: float = 1e-6,
        pool: float = 1.0,
        shrink: float = 0.3,
    ) -> "ProMPSet":
        """One ProMP a class from series (N, L, D): ``k`` bases a channel, ridge-fitted weights,
        covariances pooled across classes by ``pool`` and shrunk towards their diagonal by ``shrink``."""
        series = np.asarray(series, float)
        _, length, channels = series.shape
        psi = basis(length, k)
        w = fit_weights(series, psi, ridge)
        classes = sorted(set(labels))
        lab = np.array(labels)
        means = np.array([w[lab == c].mean(0) for c in classes])
        resid = np.vstack([w[lab == c] - means[i] for i, c in enumerate(classes)])
        pooled = resid.T @ resid / max(len(resid) - len(classes), 1)
        covs = []
        for i, c in enumerate(classes):
            wc = w[lab == c]
            own = np.cov(wc.T) if len(wc) > 1 else np.zeros_like(pooled)
            cov = pool * pooled + (1 - pool) * own
            covs.append((1 - shrink) * cov + shrink * np.diag(np.diag(cov)) + 1e-8 * np.eye(len(cov)))
        return cls.from_params(classes, means, np.array(covs), length, k, ridge)

    @classmethod
    def from_params(
        cls, classes: list[str], means: np.ndarray, covs: np.ndarray, length: int, k: int, ridge: float
    ) -> "ProMPSet":
        """Rebuild from saved means (C, K*D) and covariances (C, K*D, K*D)."""
        channels = means.shape[1] // k
        chols = [np.linalg.cholesky(c) for c in covs]
        logdets = np.array([2 * np.log(np.diag(c)).sum() for c in chols])
        promps = [ProMP(m, c, k, channels) for m, c in zip(means, covs)]
        return cls(list(classes), promps, basis(length, k), ridge, chols, logdets)

    def weights(self, series: np.ndarray) -> np.ndarray:
        """The ridge-fitted weights (N, K*D) of series (N, L, D) or (L, D)."""
        return fit_weights(np.asarray(series, float).reshape(-1, *series.shape[-2:]), self.psi, self.ridge)

    def log_likelihood(self, series: np.ndarray) -> np.ndarray:
        """(N, L, D) -> (N, C): log N(w | mu_c, Sigma_c) of each series' weights under each class."""
        from scipy.linalg import solve_triangular

        w = self.weights(series)
        out = np.empty((len(w), len(self.classes)))
        for j, (p, chol) in enumerate(zip(self.promps, self._chol)):
            z = solve_triangular(chol, (w - p.mean).T, lower=True)
            out[:, j] = -0.5 * (np.einsum("ij,ij->j", z, z) + self._logdet[j] + len(p.mean) * np.log(2 * np.pi))
        return out

    def mean_trajectories(self) -> np.ndarray:
        """Each class's mean trajectory (C, L, D)."""
        return np.array([p.mean_trajectory(self.psi) for p in self.promps])
