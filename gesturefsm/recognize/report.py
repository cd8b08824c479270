"""Confusion matrices and the scores every ``gesturefsm eval`` prints."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class ConfusionReport:
    """Rows are the true labels, columns the predictions, both over ``labels``."""

    labels: list[str]
    confusion: np.ndarray
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_pairs(cls, truth: list[str], pred: list[str], order: list[str] | None = None) -> "ConfusionReport":
        """A report from true and predicted labels; ``order`` first, the rest sorted."""
        seen = list(dict.fromkeys(list(truth) + list(pred)))
        labels = [l for l in (order or []) if l in seen] + sorted(l for l in seen if l not in (order or []))
        ix = {l: i for i, l in enumerate(labels)}
        m = np.zeros((len(labels), len(labels)), dtype=int)
        for t, p in zip(truth, pred):
            m[ix[t], ix[p]] += 1
        return cls(labels, m)

    @property
    def total(self) -> int:
        """The number of predictions counted."""
        return int(self.confusion.sum())

    @property
    def accuracy(self) -> float:
        """The share of predictions that are right (NaN when there are none)."""
        return float(np.trace(self.confusion) / self.total) if self.total else float("nan")

    def per_class(self) -> dict[str, dict]:
        """Each label's support, recall and precision (None when undefined)."""
        out = {}
        m = self.confusion
        for i, l in enumerate(self.labels):
            support = int(m[i].sum())
            predicted = int(m[:, i].sum())
            out[l] = {
                "support": support,
                "recall": float(m[i, i] / support) if support else None,
                "precision": float(m[i, i] / predicted) if predicted else None,
            }
        return out

    def as_dict(self) -> dict:
        """The report as JSON-ready values: accuracy, per-class scores, matrix, labels, extras."""
        return {
            "accuracy": self.accuracy,
            "per_class": self.per_class(),
            "confusion": self.confusion.tolist(),
            "labels": self.labels,
            **self.extra,
        }

    def text(self) -> str:
        """The matrix as text; with more than 8 labels the columns are numbered (rows say which is which)
        so that 17 gestures still fit a terminal."""
        numbered = len(self.labels) > 8
        name_w = max(11, *(len(l) for l in self.labels)) + (5 if numbered else 1)
        w = max(5, len(str(int(self.confusion.max(initial=0)))) + 1) if numbered else name_w
        cols = [str(i + 1) for i in range(len(self.labels))] if numbered else [l[: w - 1] for l in self.labels]
        head = "true \\ pred".ljust(name_w) + "".join(c.rjust(w) for c in cols) + "  recall"
        lines = [head]
        pc = self.per_class()
        for i, l in enumerate(self.labels):
            r = pc[l]["recall"]
            row = f"{i + 1:>3} {l}" if numbered else l
            lines.append(
                row.ljust(name_w)
                + "".join(str(v).rjust(w) for v in self.confusion[i])
                + (f"  {r:6.1%}" if r is not None else "       -")
            )
        prec = "".join(
            (f"{pc[l]['precision']:.0%}" if pc[l]["precision"] is not None else "-").rjust(w) for l in self.labels
        )
        lines.append("precision".ljust(name_w) + prec)
        lines.append(f"accuracy {self.accuracy:.1%} over {self.total}")
        return "\n".join(lines)

    def plot(self, path: str, title: str = "") -> None:
        """Draw the row-normalised matrix with its counts to ``path``; needs matplotlib
        (:class:`OptionError` without it)."""
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            from gesturefsm.errors import OptionError

            raise OptionError("plot", "needs matplotlib (pip install matplotlib)") from None
        m = self.confusion
        norm = m / np.maximum(m.sum(1, keepdims=True), 1)
        n = len(self.labels)
        fig, ax = plt.subplots(figsize=(1 + 0.6 * n, 1 + 0.6 * n))
        ax.imshow(norm, cmap="Blues", vmin=0, vmax=1)
        ax.set_xticks(range(n), self.labels, rotation=60, ha="right")
        ax.set_yticks(range(n), self.labels)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        for i in range(n):
            for j in range(n):
                if m[i, j]:
                    ax.text(
                        j,
                        i,
                        str(m[i, j]),
                        ha="center",
                        va="center",
                        color="white" if norm[i, j] > 0.5 else "black",
                        fontsize=7,
                    )
        ax.set_title(title or f"accuracy {self.accuracy:.1%}")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
