"""Dirichlet GP (exact GP on Dirichlet-transformed labels, gpytorch) against our variational GP,
to choose by measurement: shared/data/mmhgr, 16 poses, the first fold of held-out users.

    python bench/dirichlet_gp.py [--iters 40] [--quick]

The last line is JSON.
"""

import time
from pathlib import Path

import gpytorch
import numpy as np
import torch
from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import scan
from gesturefsm.recognize.static.learned import ece
from gesturefsm.recognize.static.data import load_static

ap = bench_parser(__doc__)
ap.add_argument("--iters", type=int, default=40)
args = ap.parse_args()
torch.set_num_threads(2)

data = load_static(scan(Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "mmhgr"), {})
classes = sorted(set(data.labels))
y = np.array([classes.index(c) for c in data.labels])
users = sorted(set(data.users))
te = np.isin(np.array(data.users), users[0::3])
if args.quick:  # a few frames of each side: the exact GP is cubic in frames
    args.iters = 2
    keep = np.zeros(len(te), bool)
    keep[::40] = True
    y, te, data.x = y[keep], te[keep], data.x[keep]
mean, std = data.x[~te].mean(0), data.x[~te].std(0) + 1e-6
z = (data.x - mean) / std
xtr, xte = torch.tensor(z[~te], dtype=torch.float32), torch.tensor(z[te], dtype=torch.float32)
lik = gpytorch.likelihoods.DirichletClassificationLikelihood(torch.tensor(y[~te]), learn_additional_noise=True)
c = lik.num_classes


class Dirichlet(gpytorch.models.ExactGP):
    def __init__(self):
        super().__init__(xtr, lik.transformed_targets, lik)
        self.mean = gpytorch.means.ConstantMean(batch_shape=torch.Size((c,)))
        self.cov = gpytorch.kernels.ScaleKernel(
            gpytorch.kernels.RBFKernel(batch_shape=torch.Size((c,)), ard_num_dims=xtr.shape[1]),
            batch_shape=torch.Size((c,)),
        )
        self.cov.base_kernel.lengthscale = float(np.sqrt(xtr.shape[1]))

    def forward(self, x):
        return gpytorch.distributions.MultivariateNormal(self.mean(x), self.cov(x))


model = Dirichlet()
model.train()
lik.train()
opt = torch.optim.Adam(model.parameters(), lr=0.1)
mll = gpytorch.mlls.ExactMarginalLogLikelihood(lik, model)
t0 = time.perf_counter()
for _ in range(args.iters):
    opt.zero_grad()
    loss = -mll(model(xtr), lik.transformed_targets).sum()
    loss.backward()
    opt.step()
train_s = time.perf_counter() - t0
model.eval()
lik.eval()
with torch.no_grad(), gpytorch.settings.fast_pred_var():
    s = model(xte).sample(torch.Size((64,))).exp()
    p = (s / s.sum(-2, keepdim=True)).mean(0).T.numpy()
    t0 = time.perf_counter()
    for i in range(20):
        _ = model(xte[i : i + 1]).mean
    ms = (time.perf_counter() - t0) / 20 * 1e3
figures = {
    "accuracy": round(float((p.argmax(1) == y[te]).mean()), 4),
    "ece": round(ece(p, y[te]), 4),
    "train_s": round(train_s, 1),
    "train_frames": int((~te).sum()),
    "ms_per_frame": round(ms, 2),
}
print(
    f"Dirichlet GP: {figures['accuracy']:.1%}, ECE {figures['ece']}, {figures['train_s']} s to train on "
    f"{figures['train_frames']} frames (cubic in frames), {figures['ms_per_frame']} ms a frame"
)
emit("dirichlet_gp", figures, args)
