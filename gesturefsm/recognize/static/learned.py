"""Learned static recognizers: a variational GP (gpytorch) and the thesis's Bayesian network.

Both map pose features (:mod:`gesturefsm.recognize.static.poseset`, standardised with
the training set's mean and spread, stored in the model) to class probabilities
and say how sure they are:

- ``probabilities`` (N, C), averaged over samples of the model's own uncertainty;
- ``entropy`` of that average (total uncertainty);
- ``epistemic``: the mutual information between the prediction and the model
  (entropy of the mean minus the mean entropy of the samples): high where the
  model has not seen data like this, whatever the class.

The GP: one latent function per class, an RBF kernel with a length scale per
feature, inducing points learned by variational inference, a softmax
likelihood (gpytorch's SoftmaxLikelihood); 64 inducing points and 80 epochs were the
best of the settings we measured (README). Prediction runs the same equations in numpy. The BNN: the thesis's 6.4.1 network,
two layers, tanh, 50 hidden units, Normal(0, 1) priors, mean-field Gaussian
posterior by the reparameterisation trick (PyMC3's ADVI, in torch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

MC_SAMPLES = 32


def _info(p_samples: torch.Tensor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, N, C) sampled probabilities -> mean probabilities, entropy, mutual information."""
    p = p_samples.mean(0)
    ent = -(p * torch.log(p.clamp_min(1e-12))).sum(-1)
    exp_ent = -(p_samples * torch.log(p_samples.clamp_min(1e-12))).sum(-1).mean(0)
    return p.numpy(), ent.numpy(), (ent - exp_ent).clamp_min(0).numpy()


def _epochs(n: int, epochs: int, batch: int, rng, step, progress=None) -> list:
    """Shuffled minibatches: ``step(indices) -> loss`` for each; the mean loss of every epoch."""
    losses = []
    for ep in range(epochs):
        perm = torch.as_tensor(rng.permutation(n))
        total = 0.0
        for i in range(0, n, batch):
            idx = perm[i : i + batch]
            total += step(idx) * len(idx)
        losses.append(total / n)
        if progress:
            progress(ep + 1, epochs, losses[-1])
    return losses


# -- the GP ----------------------------------------------------------------------------


def _gp_model(n_features: int, n_classes: int, inducing: torch.Tensor):
    import gpytorch

    class Model(gpytorch.models.ApproximateGP):
        def __init__(self):
            batch = torch.Size([n_classes])
            dist = gpytorch.variational.CholeskyVariationalDistribution(inducing.size(-2), batch_shape=batch)
            strat = gpytorch.variational.IndependentMultitaskVariationalStrategy(
                gpytorch.variational.VariationalStrategy(self, inducing, dist, learn_inducing_locations=True),
                num_tasks=n_classes,
            )
            super().__init__(strat)
            self.mean_module = gpytorch.means.ConstantMean(batch_shape=batch)
            self.covar_module = gpytorch.kernels.ScaleKernel(
                gpytorch.kernels.RBFKernel(ard_num_dims=n_features, batch_shape=batch), batch_shape=batch
            )

        def forward(self, x):
            return gpytorch.distributions.MultivariateNormal(self.mean_module(x), self.covar_module(x))

    return Model()


@dataclass
class Trained:
    """A trained classifier as saved: its kind, tensors, hyperparameters and training losses."""

    kind: str
    state: dict  # name -> tensor (saved with safetensors)
    hyper: dict
    losses: list


class GPClassifier:
    """A multiclass variational GP classifier (gpytorch) on standardised pose features."""

    kind = "gp"

    def __init__(self, n_features: int, n_classes: int, inducing: int = 64, hyper: dict | None = None):
        import gpytorch

        self.hyper = {"inducing": inducing, **(hyper or {})}
        z = torch.zeros(n_classes, inducing, n_features)
        self.model = _gp_model(n_features, n_classes, z)
        # standardised features: distances grow like sqrt(F), so start the length scales there
        self.model.covar_module.base_kernel.lengthscale = float(np.sqrt(n_features))
        self.likelihood = gpytorch.likelihoods.SoftmaxLikelihood(num_classes=n_classes, mixing_weights=False)
        self.n_classes = n_classes
        self.temperature = 1.0  # latent / T before the softmax (fitted on held-out users, see staticmodel)

    def fit(
        self,
        x: np.ndarray,
        y: np.ndarray,
        epochs: int = 80,
        lr: float = 0.03,
        seed: int = 0,
        batch: int = 512,
        progress=None,
    ) -> list:
        """Train on features ``x`` (N, F) and class indices ``y`` by the variational ELBO;
        returns the losses, one an epoch."""
        import gpytorch

        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        xt = torch.as_tensor(x, dtype=torch.float32)
        yt = torch.as_tensor(y, dtype=torch.long)
        m = self.hyper["inducing"]
        pick = rng.choice(len(x), size=min(m, len(x)), replace=len(x) < m)
        z = xt[pick].unsqueeze(0).repeat(self.n_classes, 1, 1)
        self.model.variational_strategy.base_variational_strategy.inducing_points.data.copy_(z)
        self.model.train()
        self.likelihood.train()
        opt = torch.optim.Adam([*self.model.parameters(), *self.likelihood.parameters()], lr=lr)
        mll = gpytorch.mlls.VariationalELBO(self.likelihood, self.model, num_data=len(x))
        self._np = None

        def step(idx):
            opt.zero_grad()
            loss = -mll(self.model(xt[idx]), yt[idx])
            loss.backward()
            opt.step()
            return float(loss.detach())

        return _epochs(len(x), epochs, batch, rng, step, progress)

    def latent_torch(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """gpytorch's own predictive latent mean and variance (N, C): the reference for :meth:`latent`."""
        import gpytorch

        self.model.eval()
        with torch.no_grad(), gpytorch.settings.fast_pred_var():
            f = self.model(torch.as_tensor(np.atleast_2d(x), dtype=torch.float32))
            return f.mean.numpy().astype(float), f.variance.numpy().astype(float)

    def compile(self) -> None:
        """Precompute the predictive equations in numpy (see :meth:`latent`)."""
        import gpytorch

        base = self.model.variational_strategy.base_variational_strategy
        z = base.inducing_points.detach().double().numpy()  # (C, M, F)
        vd = base._variational_distribution
        m = vd.variational_mean.detach().double().numpy()  # (C, M)
        chol = vd.chol_variational_covar.detach().double().numpy()  # (C, M, M)
        chol = np.tril(chol)
        ls = self.model.covar_module.base_kernel.lengthscale.detach().double().numpy()[:, 0, :]  # (C, F)
        out = self.model.covar_module.outputscale.detach().double().numpy()  # (C,)
        const = self.model.mean_module.constant.detach().double().numpy().reshape(-1)  # (C,)
        jitter = gpytorch.settings.variational_cholesky_jitter.value(torch.float32)
        zs = z / ls[:, None, :]
        d2 = ((zs[:, :, None, :] - zs[:, None, :, :]) ** 2).sum(-1)
        kzz = out[:, None, None] * np.exp(-0.5 * d2) + jitter * np.eye(z.shape[1])
        linv = np.linalg.inv(np.linalg.cholesky(kzz))
        self._np = {
            "zs": zs,
            "ls": ls,
            "out": out,
            "const": const,
            "linv": linv,
            "m": m,
            "d": chol @ chol.transpose(0, 2, 1) - np.eye(z.shape[1]),
        }

    def latent(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Predictive latent mean and variance (N, C) of the whitened variational GP, in numpy:
        a = L^-1 k(Z, x); mean = a.m + c; var = k(x, x) + a (S - I) a.
        gpytorch's objects rebuild the same algebra on every call, too slow a frame at sensor rate
        (tests pin the two equal; this path's time a frame is ``python bench/static_models.py``'s
        ms_per_frame)."""
        if getattr(self, "_np", None) is None:
            self.compile()
        p = self._np
        xs = np.atleast_2d(x)[:, None, None, :] / p["ls"][None, :, None, :]  # (N, C, 1, F)
        k = p["out"][None, :, None] * np.exp(-0.5 * ((xs - p["zs"][None]) ** 2).sum(-1))  # (N, C, M)
        a = np.einsum("cmn,Ncn->Ncm", p["linv"], k)
        mean = np.einsum("Ncm,cm->Nc", a, p["m"]) + p["const"]
        var = p["out"] + np.einsum("Ncm,cmn,Ncn->Nc", a, p["d"], a)
        return mean, np.maximum(var, 1e-12)

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mean class probabilities, entropy and mutual information (each over N) of ``x`` (N, F),
        from fixed Monte Carlo samples of the latent in numpy."""
        mean, var = self.latent(x)
        eps = np.random.default_rng(0).standard_normal((MC_SAMPLES, *mean.shape))  # fixed: same input, same answer
        f = (mean + np.sqrt(var) * eps) / self.temperature
        f -= f.max(-1, keepdims=True)
        e = np.exp(f)
        return _info(torch.as_tensor(e / e.sum(-1, keepdims=True)))

    def predict_torch(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same from gpytorch's predictive distribution (the reference for :meth:`predict`)."""
        import gpytorch

        self.model.eval()
        self.likelihood.eval()
        with torch.no_grad(), gpytorch.settings.fast_pred_var(), gpytorch.settings.num_likelihood_samples(MC_SAMPLES):
            f = self.model(torch.as_tensor(np.atleast_2d(x), dtype=torch.float32))  # latent (N, C)
            samples = f.rsample(torch.Size([MC_SAMPLES]))  # (S, N, C)
            return _info(torch.softmax(samples / self.temperature, -1))

    def state_dict(self) -> dict:
        """The model's and likelihood's tensors, prefixed ``model.`` and ``likelihood.``."""
        return {
            **{f"model.{k}": v for k, v in self.model.state_dict().items()},
            **{f"likelihood.{k}": v for k, v in self.likelihood.state_dict().items()},
        }

    def load_state_dict(self, state: dict) -> None:
        """Load tensors written by :meth:`state_dict`."""
        self.model.load_state_dict({k[6:]: v for k, v in state.items() if k.startswith("model.")})
        self.likelihood.load_state_dict({k[11:]: v for k, v in state.items() if k.startswith("likelihood.")})
        self._np = None


# -- the thesis's BNN ------------------------------------------------------------------------


class _BayesLinear(torch.nn.Module):
    """Mean-field Gaussian weights with a Normal(0, 1) prior, no bias (as the author's network)."""

    def __init__(self, n_in: int, n_out: int):
        super().__init__()
        self.mu = torch.nn.Parameter(torch.randn(n_in, n_out) * 0.1)
        self.rho = torch.nn.Parameter(torch.full((n_in, n_out), -4.0))

    def sample(self, s: int, generator: torch.Generator | None = None) -> torch.Tensor:
        sigma = torch.nn.functional.softplus(self.rho)
        return self.mu + sigma * torch.randn(s, *self.mu.shape, generator=generator)

    def kl(self) -> torch.Tensor:
        sigma = torch.nn.functional.softplus(self.rho)
        return (0.5 * (sigma**2 + self.mu**2 - 1) - torch.log(sigma)).sum()


class BNNClassifier(torch.nn.Module):
    """The thesis's Bayesian neural network: one tanh hidden layer, Gaussian weights learned
    variationally."""

    kind = "bnn"

    def __init__(self, n_features: int, n_classes: int, hidden: int = 50, hyper: dict | None = None):
        super().__init__()
        self.hyper = {"hidden": hidden, **(hyper or {})}
        self.l1 = _BayesLinear(n_features, hidden)
        self.l2 = _BayesLinear(hidden, n_classes)
        self.temperature = 1.0
        self._fixed = None  # (weights' versions, l1 samples, l2 samples): predict's, drawn once

    def _logits(self, x: torch.Tensor, s: int, generator: torch.Generator | None = None) -> torch.Tensor:
        h = torch.tanh(torch.einsum("nf,sfh->snh", x, self.l1.sample(s, generator)))
        return torch.einsum("snh,shc->snc", h, self.l2.sample(s, generator))

    def fit(
        self,
        x: np.ndarray,
        y: np.ndarray,
        epochs: int = 300,
        lr: float = 0.01,
        seed: int = 0,
        batch: int = 512,
        progress=None,
    ) -> list:
        """Train on features ``x`` (N, F) and class indices ``y`` by the negative ELBO;
        returns the losses (per sample), one an epoch."""
        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        xt = torch.as_tensor(x, dtype=torch.float32)
        yt = torch.as_tensor(y, dtype=torch.long)
        opt = torch.optim.Adam(self.parameters(), lr=lr)
        n = len(x)

        def step(idx):
            logits = self._logits(xt[idx], 4)
            nll = (
                torch.nn.functional.cross_entropy(
                    logits.reshape(-1, logits.shape[-1]), yt[idx].repeat(4), reduction="mean"
                )
                * n
            )
            loss = nll + self.l1.kl() + self.l2.kl()  # the negative ELBO, for the whole data set
            opt.zero_grad()
            loss.backward()
            opt.step()
            return float(loss.detach()) / n

        return _epochs(n, epochs, batch, rng, step, progress)

    def _fixed_samples(self) -> tuple[torch.Tensor, torch.Tensor]:
        """The weight samples :meth:`predict` uses (seed 0: the same input always gets the same
        answer). Drawing them was most of a live frame's time (a few ms in 15 ms), so they are
        drawn again only when a weight changes (training, loading: each bumps the tensor's version)."""
        key = tuple((p.data_ptr(), p._version) for p in (self.l1.mu, self.l1.rho, self.l2.mu, self.l2.rho))
        if self._fixed is None or self._fixed[0] != key:
            g = torch.Generator().manual_seed(0)
            self._fixed = (key, self.l1.sample(MC_SAMPLES, g), self.l2.sample(MC_SAMPLES, g))
        return self._fixed[1], self._fixed[2]

    def predict(self, x: np.ndarray):
        """Mean class probabilities, entropy and mutual information of ``x`` (N, F), from fixed
        weight samples."""
        with torch.no_grad():
            w1, w2 = self._fixed_samples()
            h = torch.tanh(torch.einsum("nf,sfh->snh", torch.as_tensor(np.atleast_2d(x), dtype=torch.float32), w1))
            logits = torch.einsum("snh,shc->snc", h, w2)
            return _info(torch.softmax(logits / self.temperature, -1))


MODELS = {"gp": GPClassifier, "bnn": BNNClassifier}


def make(kind: str, n_features: int, n_classes: int):
    """A new classifier of ``kind`` (gp, bnn); an unknown kind is an :class:`OptionError`."""
    if kind not in MODELS:
        from gesturefsm.errors import OptionError

        raise OptionError("model", f"unknown model {kind!r} (known: {', '.join(MODELS)})")
    return MODELS[kind](n_features, n_classes)


def ece(probs: np.ndarray, truth: np.ndarray, bins: int = 15) -> float:
    """Expected calibration error of the top-class probability (equal-width bins); NaN when any
    probability is not finite (such rows fall in no bin, which would read as perfect calibration)."""
    probs = np.asarray(probs, float)
    if not np.isfinite(probs).all():
        return float("nan")
    conf = probs.max(1)
    right = probs.argmax(1) == truth
    edges = np.linspace(0, 1, bins + 1)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (conf > lo) & (conf <= hi)
        if m.any():
            total += m.mean() * abs(right[m].mean() - conf[m].mean())
    return float(total)


def auroc(score_pos: np.ndarray, score_neg: np.ndarray) -> float:
    """Area under the ROC curve: the chance a positive scores above a negative (ties half),
    by the Mann-Whitney rank sum (ties take their average rank)."""
    from scipy.stats import rankdata

    ranks = rankdata(np.concatenate((score_pos, score_neg)))
    n_p, n_n = len(score_pos), len(score_neg)
    return float((ranks[:n_p].sum() - n_p * (n_p + 1) / 2) / (n_p * n_n))
