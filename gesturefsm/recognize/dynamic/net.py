"""A learned dynamic-gesture recognizer: a small 1-D convolutional network on hand21 landmark windows.

The shape of DD-Net (Yang, Li, Wang, Wang 2019), written here from its paper: each
window is resampled to ``frames`` instants of the normalised hand21 landmarks
(recognize/landmarks.py); three streams are embedded by 1-D convolutions over time:
the joint-collection distances (210 pair distances: shape, free of position and
orientation), the slow motion (frame-to-frame landmark differences) and the fast
motion (differences every second frame, at half the rate); then convolution blocks
with pooling, global max pooling and a small classifier. ``filters`` sets the
width (16: ~0.15 M parameters). The architecture defaults were chosen by
subject-wise cross-validation on the SHREC'17 train split (bench/shrec.py, README:
against 32 filters, 48 frames and 80 epochs). ``pose`` adds a fourth stream, the
landmarks themselves: the three above are blind to a still hand's orientation, which
some gesture sets (guinevere's thumbs up / down) turn on.

Training augments each window the way skeletons vary: hand scale, a rotation
about the sensor's axes, speed (a random monotone time warp and a crop of the ends),
joint noise and dropped frames. Probabilities are calibrated by a softmax
temperature fitted on held-out users of the training set (a model trained without
them, then the final one on everyone with the same epochs); ``unknown`` is said
when the top probability is under ``min_prob``. ``members`` trains that many networks with
seeds ``seed``, ``seed + 1``, ... (an :class:`Ensemble`) and averages their logits; the temperature is
then fitted to the ensemble's mean logits.

The model answers like :class:`~gesturefsm.recognize.dynamic.model.DynamicModel`
(``classes``, ``predict(tracks) -> Prediction``), so the spotter, scenarios and
``gesturefsm eval`` use it unchanged. Queries run one at a time (batch of 1), as
in the stream, through :class:`FoldedNet` (numpy, batch norm folded in): the same
function as the torch network, without torch's per-layer cost at batch 1.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from torch import nn

from gesturefsm.errors import ConfigError, DataError, OptionError
from gesturefsm.recognize import landmarks, modelcard
from gesturefsm.recognize.dynamic.model import Fold, Prediction
from gesturefsm.recognize.events import UNKNOWN

# the largest network a card may describe (the shipped ones: 16 filters, 128 hidden, 5 members)
NET_SIZE_LIMITS = {"filters": 512, "hidden": 4096, "members": 32, "frames": 1024}
FORMAT = "gesturefsm-dynamic-net"
VERSION = 1
N_POINTS = len(landmarks.NAMES)


@dataclass
class NetOptions:
    """Architecture, training and decision settings (defaults: bench/shrec.py's choice)."""

    method: str = "net"
    frames: int = 32  # instants a window is resampled to
    filters: int = 16  # width of the first embedding; the rest scale with it
    hidden: int = 128  # classifier width
    pose: bool = False  # a fourth stream, the landmarks themselves: the hand's orientation (DD-Net has none)
    dropout: float = 0.1  # in the convolution stack (the classifier's is 0.5)
    epochs: int = 40
    batch: int = 128
    lr: float = 3e-3
    weight_decay: float = 1e-4
    augment: bool = True
    calibrate_share: float = 0.2  # share of the training users held out to fit the temperature
    min_prob: float = 0.3
    seed: int = 0
    # independently seeded networks (member k trains with seed + k) whose logits are averaged; 3 chosen
    # by subject-wise cross-validation on SHREC'17 against 1 and 5 (bench/shrec.py, README)
    members: int = 3

    def __post_init__(self) -> None:
        if self.method != "net":
            raise OptionError("method", f"NetOptions.method is 'net', got {self.method!r}")
        if self.frames < 8 or self.frames % 4:
            raise ConfigError(f"frames must be a multiple of 4 and at least 8, got {self.frames}", "frames")
        if self.filters < 2 or self.epochs < 1 or self.batch < 2:
            raise OptionError("epochs", "filters and batch must be at least 2 and epochs at least 1")
        if self.members < 1:
            raise OptionError("members", f"NetOptions.members must be at least 1, got {self.members}")
        if not 0.0 <= self.calibrate_share < 1.0:
            raise ConfigError(f"calibrate_share must be in [0, 1), got {self.calibrate_share}", "calibrate_share")


# -- inputs ----------------------------------------------------------------------
def window_points(track) -> tuple[np.ndarray, np.ndarray]:
    """A track's normalised landmarks ``(T, 21, 3)`` and times ``(T,)``, strictly increasing."""
    p = landmarks.normalised(landmarks.from_track(track))
    t = np.asarray(track.t, float)
    keep = np.concatenate([[True], np.diff(t) > 0])
    if keep.sum() < 2:
        raise DataError("a window needs at least two distinct timestamps")
    return p[keep], t[keep]


def resample(p: np.ndarray, t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Linear interpolation of landmarks ``p`` (T, 21, 3) at times ``u`` (L,) -> (L, 21, 3)."""
    j = np.clip(np.searchsorted(t, u, side="right") - 1, 0, len(t) - 2)
    w = np.clip((u - t[j]) / np.maximum(t[j + 1] - t[j], 1e-12), 0.0, 1.0)[:, None, None]
    return p[j] * (1 - w) + p[j + 1] * w


def streams(q: torch.Tensor, pairs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The network's inputs from resampled landmarks ``q`` (B, L, 21, 3) and flat joint-pair indices
    ``pairs`` (210,) into a 21 x 21 matrix:
    joint-collection distances (B, 210, L), slow motion (B, 63, L) and fast motion (B, 63, L/2),
    channels first."""
    b, n = q.shape[:2]
    pts = q.reshape(b * n, N_POINTS, 3)
    # every pair's distance, then the upper triangle's (index_select on a contiguous last dimension:
    # a gather over the joint dimension was most of a training step)
    full = torch.cdist(pts, pts, compute_mode="donot_use_mm_for_euclid_dist").reshape(b, n, N_POINTS * N_POINTS)
    jcd = full.index_select(2, pairs)
    flat = q.reshape(b, n, -1)
    slow = torch.diff(flat, dim=1, prepend=flat[:, :1])
    half = flat[:, ::2]
    fast = torch.diff(half, dim=1, prepend=half[:, :1])
    return jcd.transpose(1, 2), slow.transpose(1, 2), fast.transpose(1, 2)


def _rotations(n: int, deg: tuple[float, float, float], g: torch.Generator) -> torch.Tensor:
    """``n`` random rotations (n, 3, 3): about x, y, z by up to ``deg`` degrees each."""
    r = torch.eye(3).repeat(n, 1, 1)
    for axis, lim in enumerate(deg):
        a = (torch.rand(n, generator=g) * 2 - 1) * math.radians(lim)
        c, s = torch.cos(a), torch.sin(a)
        i, k = [(1, 2), (2, 0), (0, 1)][axis]
        m = torch.eye(3).repeat(n, 1, 1)
        m[:, i, i], m[:, i, k], m[:, k, i], m[:, k, k] = c, -s, s, c
        r = m @ r
    return r


def augmented(dense: torch.Tensor, frames: int, g: torch.Generator) -> torch.Tensor:
    """Random variants of windows ``dense`` (B, D, 21, 3) (resampled evenly to D > ``frames`` instants),
    resampled to ``frames``: dropped frames (up to 20%, bridged linearly as live resampling does),
    speed (a power-law time warp, ends cropped up to 10%), rotation (about y up to 20°, x and z up to
    10°), scale (0.85-1.15) and joint noise (0.02 hand sizes)."""
    b, d = dense.shape[:2]
    idx = torch.arange(d).expand(b, d)
    keep = torch.rand(b, d, generator=g) >= torch.rand(b, 1, generator=g) * 0.2
    keep[:, 0] = keep[:, -1] = True
    left = torch.cummax(torch.where(keep, idx, 0), dim=1).values
    right = d - 1 - torch.cummax(torch.where(keep, d - 1 - idx, 0).flip(1), dim=1).values.flip(1)
    lo = torch.rand(b, 1, generator=g) * 0.1
    hi = 1 - torch.rand(b, 1, generator=g) * 0.1
    gamma = torch.exp((torch.rand(b, 1, generator=g) * 2 - 1) * 0.3)
    x = (lo + (hi - lo) * torch.linspace(0, 1, frames) ** gamma) * (d - 1)  # (B, L) grid positions
    f = x.floor().long().clamp(0, d - 2)
    l_i, r_i = left.gather(1, f), right.gather(1, f + 1)
    w = ((x - l_i) / (r_i - l_i).clamp(min=1)).clamp(0, 1)[..., None, None]
    rows = torch.arange(b)[:, None]
    q = dense[rows, l_i] * (1 - w) + dense[rows, r_i] * w
    scale = 0.85 + 0.3 * torch.rand(b, 1, 1, 1, generator=g)
    q = torch.einsum("bij,blkj->blki", _rotations(b, (10.0, 20.0, 10.0), g), q) * scale
    return q + 0.02 * torch.randn(q.shape, generator=g)


def plain(p: np.ndarray, t: np.ndarray, frames: int) -> np.ndarray:
    """A window resampled evenly to ``frames`` instants (what inference sees)."""
    return resample(p, t, np.linspace(t[0], t[-1], frames))


def query_window(track, frames: int) -> np.ndarray:
    """``plain(*window_points(track), frames)`` as float32 ``(frames, 21, 3)``, made for one live query:
    the landmarks are resampled first and normalised after (the mean wrist and the hand size still
    over every frame), which interpolation's weights summing to one make the same numbers, on
    ``frames`` instants instead of the window's T; no copy of the kept frames."""
    p = landmarks.from_track(track)
    t = np.asarray(track.t, float)
    kept = np.flatnonzero(np.concatenate([[True], t[1:] > t[:-1]]))
    if len(kept) < 2:
        raise DataError("a window needs at least two distinct timestamps")
    centre, size = landmarks.centre_and_size(p)
    tk = t[kept]
    u = np.linspace(tk[0], tk[-1], frames)
    # resample()'s interval, clip(searchsorted(tk, u) - 1, 0, n - 2), without the clip: u starts at tk[0]
    j = np.searchsorted(tk[1:-1], u, side="right")
    w = ((u - tk[j]) / (tk[j + 1] - tk[j]))[:, None]  # kept times increase strictly: w is in [0, 1]
    lo, hi = (kept[j], kept[j + 1]) if len(kept) < len(t) else (j, j + 1)
    flat = p.reshape(len(p), -1)
    a = flat[lo]
    q = a + (flat[hi] - a) * w
    q -= np.tile(centre, N_POINTS)
    q *= 1.0 / size
    return q.astype(np.float32).reshape(frames, N_POINTS, 3)


@contextmanager
def one_thread():
    """Run torch on one thread: these layers are too small to gain from a second, and on shared cores
    two threads waiting on each other made training ten times slower (measured: 177 s against 17 s)."""
    before = torch.get_num_threads()
    if before == 1:  # already: setting it again costs more than a small query
        yield
        return
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


# -- network ---------------------------------------------------------------------
def _conv(cin: int, cout: int, k: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv1d(cin, cout, k, padding=k // 2, bias=False), nn.BatchNorm1d(cout), nn.LeakyReLU(0.2))


def _embed(cin: int, f: int, drop: float) -> nn.Sequential:
    return nn.Sequential(
        _conv(cin, 2 * f, 1),
        nn.Dropout1d(drop),
        _conv(2 * f, f, 3),
        nn.Dropout1d(drop),
        _conv(f, f, 1),
        nn.Dropout1d(drop),
    )


def _block(cin: int, cout: int, drop: float, pool: bool) -> nn.Sequential:
    layers = [_conv(cin, cout, 3), _conv(cout, cout, 3)]
    if pool:
        layers.append(nn.MaxPool1d(2))
    layers.append(nn.Dropout1d(drop))
    return nn.Sequential(*layers)


class DDNet(nn.Module):
    """Resampled landmark windows (B, L, 21, 3) -> class logits, through :func:`streams`."""

    def __init__(self, classes: int, filters: int = 16, hidden: int = 128, dropout: float = 0.1, pose: bool = False):
        super().__init__()
        f = filters
        i, j = torch.triu_indices(N_POINTS, N_POINTS, 1)
        self.register_buffer("pairs", i * N_POINTS + j, persistent=False)
        self.jcd = nn.Sequential(_embed(len(landmarks.PAIRS[0]), f, dropout), nn.MaxPool1d(2))
        self.slow = nn.Sequential(_embed(3 * N_POINTS, f, dropout), nn.MaxPool1d(2))
        self.fast = _embed(3 * N_POINTS, f, dropout)
        # the window's landmarks about its mean wrist: JCD and motion are blind to a still hand's
        # orientation (thumbs up against thumbs down), which some gesture sets turn on
        self.pose = nn.Sequential(_embed(3 * N_POINTS, f, dropout), nn.MaxPool1d(2)) if pose else None
        self.body = nn.Sequential(
            _block((4 if pose else 3) * f, 2 * f, dropout, True),
            _block(2 * f, 4 * f, dropout, True),
            _block(4 * f, 8 * f, dropout, False),
        )
        self.head = nn.Sequential(
            nn.Linear(8 * f, hidden),
            nn.BatchNorm1d(hidden),
            nn.LeakyReLU(0.2),
            nn.Dropout(0.5),
            nn.Linear(hidden, hidden),
            nn.BatchNorm1d(hidden),
            nn.LeakyReLU(0.2),
            nn.Dropout(0.5),
            nn.Linear(hidden, classes),
        )

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        """Class logits (B, C) of landmark windows ``q`` (B, L, 21, 3)."""
        jcd, slow, fast = streams(q, self.pairs)
        parts = [self.jcd(jcd), self.slow(slow), self.fast(fast)]
        if self.pose is not None:
            parts.append(self.pose(q.reshape(q.shape[0], q.shape[1], -1).transpose(1, 2)))
        x = torch.cat(parts, dim=1)
        return self.head(self.body(x).amax(dim=-1))


class Ensemble(nn.Module):
    """Independently trained :class:`DDNet` members of one shape: their logits averaged (B, C).

    The logits, not the probabilities, are averaged: the ensemble is then one logit vector like a
    single network, so one softmax temperature is fitted to it as to a single net (on the ensemble's
    held-out logits), and the code for a single net's probabilities serves unchanged. On the SHREC'17
    folds the probabilities' mean was the worse by 0.2 points (bench/shrec.py's ``net14_ensembles``,
    README)."""

    def __init__(self, nets: list[DDNet]):
        super().__init__()
        self.members = nn.ModuleList(nets)

    def member_logits(self, q: torch.Tensor) -> torch.Tensor:
        """Every member's class logits (N, B, C) of landmark windows ``q`` (B, L, 21, 3)."""
        return torch.stack([m(q) for m in self.members])

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        """The members' mean class logits (B, C) of landmark windows ``q`` (B, L, 21, 3)."""
        return self.member_logits(q).mean(0)


def members_of(net: nn.Module) -> list[DDNet]:
    """The networks of a model's ``net``: an :class:`Ensemble`'s members, or the one :class:`DDNet`."""
    return list(net.members) if isinstance(net, Ensemble) else [net]


def parameter_count(net: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad)


# Products of at least this many multiply-adds go through torch's (one thread), the rest numpy's:
# measured on a 2-core x86-64 machine (bench/cpuref.py: 50-100 ns a loop step), numpy's OpenBLAS is
# the faster for the small ones (2-8 us against 5-9 us) and up to twice as slow for the last
# blocks' few long rows (60 us against 34 us for 4 x 384 x 128); OpenBLAS would also take both
# cores for a product of more than 2^18.
_TORCH_MACS = 1 << 16


def _matmul(x: np.ndarray, w: np.ndarray, wt: torch.Tensor) -> np.ndarray:
    """``x @ w`` (``wt`` is ``w`` as a tensor) by whichever library is faster at its size."""
    if x.shape[0] * x.shape[1] * w.shape[1] < _TORCH_MACS:
        return x @ w
    return torch.mm(torch.from_numpy(x), wt).numpy()


def _member_matmul(x: np.ndarray, w: np.ndarray, wt: torch.Tensor) -> np.ndarray:
    """Every member's ``x[n] @ w[n]`` (N, T, Cout) in one call: one member's as :func:`_matmul`, more
    members' as one stacked product (numpy's for the small ones, torch's ``bmm`` for the large)."""
    if x.shape[0] == 1:
        return _matmul(x[0], w[0], wt)[None]
    if x.size * w.shape[2] < _TORCH_MACS:
        return np.matmul(x, w)
    return torch.bmm(torch.from_numpy(np.ascontiguousarray(x)), wt).numpy()


def _folded_conv(seqs: list) -> tuple:
    """The members' conv + batch-norm blocks as ``("conv", kernel, weights (N, K*Cin, Cout), the same as a
    tensor (one member: its (K*Cin, Cout)), bias (N, 1, Cout))`` for time-major input: row ``o*Cin + c``
    of a member's weights takes input channel c at time ``o - K//2``."""
    ws, bs = [], []
    for seq in seqs:
        conv, bn = seq[0], seq[1]
        scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
        w = conv.weight * scale[:, None, None]  # (Cout, Cin, K)
        out, cin, k = w.shape
        ws.append(w.permute(2, 1, 0).reshape(k * cin, out))
        bs.append(bn.bias - bn.running_mean * scale)
    w = np.ascontiguousarray(torch.stack(ws).numpy(), np.float32)
    wt = torch.from_numpy(w[0] if len(seqs) == 1 else w)
    return "conv", k, w, wt, torch.stack(bs).numpy().astype(np.float32)[:, None, :]


def _folded_linear(lins: list, bns: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The members' linear layers (and the batch norms after them) as (weights (N, Cin, Cout), bias (N, Cout))."""
    ws, bs = [], []
    for lin, bn in zip(lins, bns or [None] * len(lins)):
        w, b = lin.weight, lin.bias
        if bn is not None:
            scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
            w, b = w * scale[:, None], (b - bn.running_mean) * scale + bn.bias
        ws.append(w.T)
        bs.append(b)
    return np.ascontiguousarray(torch.stack(ws).numpy(), np.float32), torch.stack(bs).numpy().astype(np.float32)


def _folded_stack(seqs: list) -> list:
    """The members' convolution stacks (one module each, of one shape) as steps: ``("conv", ...)`` a
    convolution + batch norm + leaky ReLU (:func:`_folded_conv`), ``("pool",)`` a max-pool by 2;
    dropout drops out (eval)."""
    steps = []
    for mods in zip(*seqs):
        mod = mods[0]
        if isinstance(mod, nn.Sequential) and isinstance(mod[0], nn.Conv1d):
            if mod[0].kernel_size[0] not in (1, 3) or mod[0].padding[0] != mod[0].kernel_size[0] // 2:
                raise TypeError(f"no folded form for a kernel of {mod[0].kernel_size[0]}")
            steps.append(_folded_conv(mods))
        elif isinstance(mod, nn.Sequential):
            steps += _folded_stack(mods)
        elif isinstance(mod, nn.MaxPool1d):
            steps.append(("pool",))
        elif not isinstance(mod, (nn.Dropout, nn.Dropout1d)):
            raise TypeError(f"no folded form for {type(mod).__name__}")
    return steps


def _shared_input(steps: list) -> list:
    """A stream's steps with its first (kernel-1) convolution made one product for every member: the
    members read the same input, so their weights sit side by side, ``("shared", (Cin, N*Cout), tensor,
    bias (N*Cout,), N)``."""
    kind, k, w, _, b = steps[0]
    if kind != "conv" or k != 1:
        raise TypeError("a stream's first layer is a kernel-1 convolution")
    n, cin, cout = w.shape
    side = np.ascontiguousarray(w.transpose(1, 0, 2).reshape(cin, n * cout))
    return [("shared", side, torch.from_numpy(side), b.reshape(-1), n), *steps[1:]]


def _leaky(y: np.ndarray) -> np.ndarray:
    """LeakyReLU(0.2) in place (``max(y, 0.2 y)``)."""
    return np.maximum(y, 0.2 * y, out=y)


class FoldedNet:
    """A :class:`DDNet`'s (or an :class:`Ensemble`'s) eval-mode forward for one window in numpy float32:
    time-major, batch norm folded into the weights, each convolution one matrix product for all the
    members at once (their first layers side by side, the rest stacked). The same function as
    ``net.eval()(q[None])[0]`` to float rounding (tests/test_shrec_net.py). At batch 1 the layers are
    tiny and a torch call costs several microseconds whatever its size, so the traced, frozen network
    spent most of a query around its products (bench/shrec.py's latency part). Built from the
    network as it is: rebuild it after changing the weights. Call it under :func:`one_thread`: on
    two threads torch's products wait on each other (measured at load: 0.9 ms for one of 34 us)."""

    def __init__(self, net: nn.Module):
        nets = members_of(net)
        self.members = len(nets)
        with torch.no_grad():
            self.jcd, self.slow, self.fast = (
                _shared_input(_folded_stack([getattr(m, s) for m in nets])) for s in ("jcd", "slow", "fast")
            )
            self.pose = None if nets[0].pose is None else _shared_input(_folded_stack([m.pose for m in nets]))
            self.body = _folded_stack([m.body for m in nets])
            hs = [m.head for m in nets]
            self.head = [
                _folded_linear([h[0] for h in hs], [h[1] for h in hs]),
                _folded_linear([h[4] for h in hs], [h[5] for h in hs]),
                _folded_linear([h[8] for h in hs]),
            ]
        i, j = landmarks.PAIRS
        # the 210 pair differences as one product: +1 at the first joint, -1 at the second (exact)
        self.pair_diff = np.zeros((N_POINTS, len(i)), np.float32)
        self.pair_diff[i, np.arange(len(i))] = 1.0
        self.pair_diff[j, np.arange(len(i))] = -1.0

    @staticmethod
    def _run(steps: list, x: np.ndarray) -> np.ndarray:
        """Folded steps on time-major ``x``: (T, C) before a ``shared`` step, else (N, T, C)."""
        for step in steps:
            kind = step[0]
            if kind == "pool":
                m, t, c = x.shape
                x = x[:, : t // 2 * 2].reshape(m, t // 2, 2, c).max(2)
                continue
            if kind == "shared":  # (T, Cin) -> every member's channels side by side -> (N, T, Cout)
                _, w, wt, b, m = step
                z = _matmul(x, w, wt)
                z += b
                x = _leaky(z).reshape(len(z), m, -1).transpose(1, 0, 2)
                if m > 1:
                    x = np.ascontiguousarray(x)
                continue
            _, k, w, wt, b = step
            if k == 3:  # the shifted copies side by side (zero padding), then one product
                m, t, c = x.shape
                cols = np.zeros((m, t, 3 * c), np.float32)
                cols[:, 1:, :c] = x[:, :-1]
                cols[:, :, c : 2 * c] = x
                cols[:, :-1, 2 * c :] = x[:, 1:]
                x = cols
            z = _member_matmul(x, w, wt)
            z += b
            x = _leaky(z)
        return x

    def member_logits(self, q: np.ndarray) -> np.ndarray:
        """Every member's logits ``(N, C)`` of one resampled window ``q`` (L, 21, 3)."""
        q = np.asarray(q, np.float32)
        n = q.shape[0]
        # per coordinate and contiguous: numpy multiplies a strided stack without BLAS, ~25x slower
        d = np.ascontiguousarray(q.transpose(2, 0, 1)) @ self.pair_diff  # (3, L, 210)
        d *= d
        jcd = np.sqrt(d[0] + d[1] + d[2])
        flat = q.reshape(n, -1)
        slow = np.diff(flat, axis=0, prepend=flat[:1])
        half = flat[::2]
        fast = np.diff(half, axis=0, prepend=half[:1])
        parts = [self._run(self.jcd, jcd), self._run(self.slow, slow), self._run(self.fast, fast)]
        if self.pose is not None:
            parts.append(self._run(self.pose, flat))
        x = np.concatenate(parts, 2)
        x = self._run(self.body, x).max(1)  # (N, C)
        for i, (w, b) in enumerate(self.head):
            # vectors times matrices: einsum's own loop, ~3x faster here than BLAS's gemv (and one core)
            x = np.einsum("ni,nij->nj", x, w) + b
            if i < len(self.head) - 1:
                x = _leaky(x)
        return x

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """Logits ``(C,)`` of one resampled window ``q`` (L, 21, 3): the members' mean (:class:`Ensemble`)."""
        x = self.member_logits(q)
        return x[0] if self.members == 1 else x.mean(0)


# -- the model -------------------------------------------------------------------
@dataclass
class NetModel:
    """A trained network recognizer: its options, classes, the network (a :class:`DDNet`, or an
    :class:`Ensemble` of ``opts.members`` of them), the softmax temperature and the training card."""

    opts: NetOptions
    classes: list[str]
    net: DDNet | Ensemble
    temperature: float = 1.0
    card: dict = field(default_factory=dict)
    _folded: FoldedNet | None = field(default=None, repr=False)

    def logits(self, q: np.ndarray) -> np.ndarray:
        """Class logits of resampled windows ``q`` (B, L, 21, 3)."""
        x = torch.as_tensor(q, dtype=torch.float32)
        with torch.inference_mode():
            return self.net.eval()(x).numpy().astype(float)

    def logits_one(self, q: np.ndarray) -> np.ndarray:
        """Logits of one window ``q`` (L, 21, 3) through the :class:`FoldedNet` (made on the first call)."""
        self._fold()
        with one_thread():
            return self._folded(q).astype(float)

    def probabilities(self, logits: np.ndarray) -> np.ndarray:
        """Calibrated class probabilities from logits."""
        z = logits / self.temperature
        z = z - z.max(-1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(-1, keepdims=True)

    def _answer(self, logits: np.ndarray, ms: float) -> Prediction:
        """A :class:`Prediction` from logits (N, C)."""
        probs = self.probabilities(logits.reshape(-1, len(self.classes)))
        labels = [UNKNOWN if p.max() < self.opts.min_prob else self.classes[int(p.argmax())] for p in probs]
        return Prediction(probs, labels, -np.log(probs.max(1) + 1e-12), ms)

    def predict_windows(self, windows: list[tuple[np.ndarray, np.ndarray]]) -> Prediction:
        """Prediction for (landmarks, times) windows, one network call each (batch of 1, as live)."""
        self._fold()
        t0 = time.perf_counter()
        with one_thread():  # its larger products are torch's: two threads on busy cores wait on each other
            logits = np.array([self._folded(plain(p, t, self.opts.frames)) for p, t in windows], float)
        ms = (time.perf_counter() - t0) * 1000 / max(len(windows), 1)
        return self._answer(logits, ms)

    def _fold(self) -> None:
        """Fold the network once, outside any timing."""
        if self._folded is None:
            self._folded = FoldedNet(self.net.eval())

    def predict(self, tracks) -> Prediction:
        """Prediction for :class:`~gesturefsm.recognize.dynamic.trajectory.Track` windows, one at a time
        (batch of 1, as live); ``ms_per_query`` includes making the landmarks."""
        self._fold()
        t0 = time.perf_counter()
        with one_thread():
            logits = np.array([self._folded(query_window(tr, self.opts.frames)) for tr in tracks], float)
        return self._answer(logits, (time.perf_counter() - t0) * 1000 / max(len(tracks), 1))


def _fit(windows, y: np.ndarray, n_classes: int, o: NetOptions, progress=None, init: DDNet | None = None) -> DDNet:
    """Train a network on (landmarks, times) windows with labels ``y`` (on one thread): a fresh one, or
    one starting from ``init``'s weights (all but the last layer, whose classes differ)."""
    with one_thread():
        return _fit_loop(windows, y, n_classes, o, progress, init)


def _fit_members(windows, y, n_classes: int, o: NetOptions, progress=None, init=None) -> DDNet | Ensemble:
    """``o.members`` networks trained one after another, member k with seed ``o.seed + k`` (so a
    member is the same network whatever the ensemble's size, and member 0 is the single net of
    ``seed``); member k of a pre-trained ``init`` starts member k (modulo its size). One member is
    a plain :class:`DDNet`, more an :class:`Ensemble`."""
    starts = members_of(init) if init is not None else [None]
    nets = [
        _fit(windows, y, n_classes, replace(o, seed=o.seed + k), progress, starts[k % len(starts)])
        for k in range(o.members)
    ]
    return nets[0] if len(nets) == 1 else Ensemble(nets).eval()


def _start_from(net: DDNet, init: DDNet) -> None:
    """Copy ``init``'s weights into ``net`` except the classifier's last layer."""
    last = f"head.{len(net.head) - 1}."
    mine = net.state_dict()
    theirs = {k: v for k, v in init.state_dict().items() if not k.startswith(last)}
    bad = [k for k, v in theirs.items() if k not in mine or mine[k].shape != v.shape]
    if bad:
        raise ConfigError(f"the pre-trained network does not fit these options ({bad[0]})", "init")
    net.load_state_dict(theirs, strict=False)


def _fit_loop(windows, y, n_classes, o, progress, init=None) -> DDNet:
    torch.manual_seed(o.seed)
    rng = np.random.default_rng(o.seed)
    net = DDNet(n_classes, o.filters, o.hidden, o.dropout, o.pose)
    if init is not None:
        _start_from(net, init)
    opt = torch.optim.AdamW(net.parameters(), lr=o.lr, weight_decay=o.weight_decay)
    batch = max(2, min(o.batch, math.ceil(len(y) / 4)))  # small sets: still four steps an epoch
    steps = o.epochs * math.ceil(len(y) / batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=o.lr, total_steps=steps, pct_start=0.1)
    loss_fn = nn.CrossEntropyLoss(label_smoothing=0.1)
    g = torch.Generator().manual_seed(o.seed)
    dense = torch.as_tensor(
        np.array([plain(p, t, 2 * o.frames if o.augment else o.frames) for p, t in windows]), dtype=torch.float32
    )
    yt = torch.from_numpy(np.asarray(y, np.int64))
    for ep in range(o.epochs):
        net.train()
        order = rng.permutation(len(y))
        if len(order) % batch == 1:  # batch norm cannot train on a batch of one
            order = order[:-1]
        total = 0.0
        for s in range(0, len(order), batch):
            idx = order[s : s + batch]
            q = augmented(dense[idx], o.frames, g) if o.augment else dense[idx]
            logits = net(q)
            loss = loss_fn(logits, yt[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(idx)
        if progress is not None:
            progress(ep + 1, o.epochs, total / len(order))
    net.eval()
    return net


def nll(logits: np.ndarray, truth: np.ndarray) -> float:
    """The mean negative log-likelihood of class indices ``truth`` under the softmax of ``logits`` (N, C)."""
    z = logits - logits.max(1, keepdims=True)
    logp = z - np.log(np.exp(z).sum(1, keepdims=True))
    return float(-logp[np.arange(len(truth)), truth].mean())


def fit_temperature(logits: np.ndarray, truth: np.ndarray) -> float:
    """The softmax temperature minimising held-out negative log-likelihood (grid, then refined), within
    0.25-30: held-out recordings all right would otherwise drive it to zero (certainty from a few)."""
    grid = np.logspace(np.log10(0.25), np.log10(30.0), 61)
    best = grid[int(np.argmin([nll(logits / t, truth) for t in grid]))]
    fine = best * np.logspace(-0.05, 0.05, 21)
    return float(fine[int(np.argmin([nll(logits / t, truth) for t in fine]))])


def _calibration_split(users: np.ndarray, share: float, seed: int) -> np.ndarray:
    """Which recordings to hold out for the temperature: ``share`` of the users (at least one), or
    with one user, every fifth recording."""
    names = np.unique(users)
    if len(names) < 2:
        return np.arange(len(users)) % 5 == 0
    k = min(len(names) - 1, max(1, round(share * len(names))))
    held = np.random.default_rng(seed).choice(names, k, replace=False)
    return np.isin(users, held)


def train(
    tracks,
    labels: list[str],
    users: list[str],
    opts: NetOptions | None = None,
    summary: dict | None = None,
    progress=None,
    calibrate: bool = True,
    init: NetModel | None = None,
) -> NetModel:
    """Train on tracks (one per recording) labelled ``labels`` by ``users``; with ``calibrate``, first
    a model without some users to fit the temperature on them (training takes ~1.8x as long). With
    ``opts.members`` above 1, that many networks each time (seeds ``seed + k``), the temperature fitted
    to their mean logits on the held-out users (one split for all members: the ensemble's
    temperature needs users none of its members saw), ``members`` times the training. With
    ``init``, a model of the same width trained on other data (hand21 is every tracker's), the
    networks start from its weights: fine-tuning, for data sets too small to learn from scratch."""
    o = opts or NetOptions()
    classes = sorted(set(labels))
    if len(classes) < 2:
        raise OptionError("data", f"a dynamic model needs at least two gestures, got {classes}")
    t0 = time.perf_counter()
    windows = [window_points(tr) for tr in tracks]
    y = np.array([classes.index(c) for c in labels])
    users_a = np.asarray(users)
    calib = {}
    temperature = 1.0
    if calibrate and o.calibrate_share > 0:
        held = _calibration_split(users_a, o.calibrate_share, o.seed)
        if len(set(y[~held])) == len(classes) and held.any():
            keep = [w for w, h in zip(windows, held) if not h]
            part = _fit_members(keep, y[~held], len(classes), o, progress, init and init.net)
            m = NetModel(o, classes, part)
            lg = np.array([m.logits(plain(p, t, o.frames)[None])[0] for (p, t), h in zip(windows, held) if h])
            temperature = fit_temperature(lg, y[held])
            calib = {
                "heldout_users": sorted(set(users_a[held])),
                "heldout_queries": int(held.sum()),
                "heldout_accuracy": round(float((lg.argmax(1) == y[held]).mean()), 4),
                "temperature": temperature,
            }
    net = _fit_members(windows, y, len(classes), o, progress, init and init.net)
    card = {
        "trained_s": round(time.perf_counter() - t0, 2),
        "samples": len(tracks),
        "users": sorted(set(users)),
        "counts": {c: labels.count(c) for c in classes},
        "parameters": parameter_count(net),
        "parameters_per_member": parameter_count(members_of(net)[0]),
        "calibration": calib,
        **(
            {"pretrained": {"classes": init.classes, **{k: init.card.get(k) for k in ("samples", "data")}}}
            if init
            else {}
        ),
        **(summary or {}),
    }
    return NetModel(o, classes, net, temperature, card)


def leave_one_user_out(data, opts: NetOptions | None = None):
    """Train without each user in turn (uncalibrated: the temperature does not change the top class)
    and predict that user's recordings."""
    out = []
    for u in sorted(set(data.users)):
        tr = [i for i, x in enumerate(data.users) if x != u]
        te = [i for i, x in enumerate(data.users) if x == u]
        part = data.subset(tr)
        m = train(part.tracks, part.labels, part.users, opts, calibrate=False)
        out.append(Fold(u, te, m, m.predict([data.tracks[i] for i in te])))
    return out


# -- files -----------------------------------------------------------------------
def save(model: NetModel, out: str | Path) -> Path:
    """Write the model folder (weights.safetensors + card.json); an ensemble's weights are its members'
    under ``members.K.``, a single network's as before ensembles."""
    state = {k: v for k, v in model.net.state_dict().items()}
    card = {
        "format": FORMAT,
        "version": VERSION,
        "landmarks": landmarks.describe(),
        "options": asdict(model.opts),
        "classes": model.classes,
        "temperature": model.temperature,
        "training": model.card,
    }
    return modelcard.write(out, state, card)


def _check_option_types(options, card_path: Path) -> None:
    """Refuse a card whose options are not the network's, each of its default's type: a width of
    4.5 or "8" would otherwise reach torch's layers, far from the card."""
    if not isinstance(options, dict):
        raise ConfigError(f"card.json: options must be an object, got {modelcard.short(options)}", str(card_path))
    defaults = asdict(NetOptions())
    for key, v in options.items():
        if key not in defaults:
            raise ConfigError(f"card.json: options.{key} is no option of the network", str(card_path))
        want = type(defaults[key])
        if want is bool:
            ok = isinstance(v, bool)
        elif want is int:
            ok = isinstance(v, int) and not isinstance(v, bool)
        elif want is float:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        else:
            ok = isinstance(v, want)
        if not ok:
            kind = {bool: "true or false", int: "a whole number", float: "a finite number"}.get(want, want.__name__)
            raise ConfigError(f"card.json: options.{key} must be {kind}, got {modelcard.short(v)}", str(card_path))


def load(model_dir: str | Path) -> NetModel:
    """A saved model (one network or an ensemble, by its card's ``members``); refused when its landmark
    set, options or weights do not fit this code."""
    card, state, card_path = modelcard.read(model_dir, FORMAT, VERSION)
    landmarks.check_card(card.get("landmarks"), str(card_path))
    _check_option_types(card.get("options"), card_path)
    try:
        # folders from before ensembles have no "members": one network
        opts = NetOptions(**{"members": 1, **card["options"]})
        classes = list(card["classes"])
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"card.json: missing or bad field {e}", str(card_path)) from None
    temperature = modelcard.number(
        card.get("temperature"), "temperature", card_path, lo=modelcard.TEMPERATURE[0], hi=modelcard.TEMPERATURE[1]
    )
    for key, hi in NET_SIZE_LIMITS.items():  # before the network is built: a width of 1e9 is memory, not a model
        if getattr(opts, key) > hi:
            raise ConfigError(
                f"card.json: options.{key} must be at most {hi}, got {getattr(opts, key)}", str(card_path)
            )
    nets = [DDNet(len(classes), opts.filters, opts.hidden, opts.dropout, opts.pose) for _ in range(opts.members)]
    net = nets[0] if len(nets) == 1 else Ensemble(nets)
    try:
        net.load_state_dict(state)
    except RuntimeError as e:
        first = str(e).splitlines()[0]
        raise ConfigError(
            f"the weights do not fit the card's network: {first}", str(Path(model_dir) / modelcard.WEIGHTS)
        ) from None
    net.eval()
    return NetModel(opts, classes, net, temperature, card.get("training", {}))
