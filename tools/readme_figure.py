"""Draw ``docs/readme.png``: the Marschner–Lobb signal reconstructed three ways.

The README's picture is rendered by the project itself: a slice z = 0 through the
41³ Marschner–Lobb volume upsampled 8x with volvis_ref's nearest, trilinear and
Catmull–Rom interpolators, beside the analytic signal.

    python tools/readme_figure.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import volvis_ref as vr  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "readme.png"


def main() -> None:
    ml = vr.datasets.marschner_lobb(shape=(41, 41, 41))
    n = 321
    u = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(u, u, indexing="ij")
    points = np.column_stack([a.ravel(), b.ravel(), np.zeros(a.size)])  # the plane z = 0
    panels = [
        ("analytic", ml.function(points)),
        ("nearest", vr.interpolate.nearest(ml.values, points, spacing=ml.spacing,
                                           origin=ml.origin)),
        ("trilinear", vr.interpolate.trilinear(ml.values, points, spacing=ml.spacing,
                                               origin=ml.origin)),
        ("Catmull–Rom", vr.interpolate.cubic(ml.values, points, kind="catmull-rom",
                                             spacing=ml.spacing, origin=ml.origin)),
    ]
    lo, hi = panels[0][1].min(), panels[0][1].max()
    fig, axes = plt.subplots(1, len(panels), figsize=(12, 3.4), constrained_layout=True)
    for ax, (title, values) in zip(axes, panels):
        ax.imshow(values.reshape(n, n).T, origin="lower", extent=(-1, 1, -1, 1),
                  cmap="magma", vmin=lo, vmax=hi, interpolation="nearest")
        ax.set_title(title)
        ax.set_xlabel("x (axis i)")
        ax.set_xticks([-1, 0, 1])
        ax.set_yticks([-1, 0, 1])
    axes[0].set_ylabel("y (axis j)")
    fig.suptitle("Marschner–Lobb test signal (41³ samples), slice z = 0: reconstruction filters "
                 "compared with volvis_ref.interpolate", fontsize=11)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=90)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
