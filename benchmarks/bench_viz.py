"""Off-screen pictures of volvis_ref.viz against the same picture drawn with pyvista alone.

Two problems, each a 640 x 480 off-screen screenshot from a new plotter
(what a notebook cell pays when it shows a picture):

* a sphere mesh of about 80,000 triangles: ``viz.screenshot(mesh)`` (axes,
  triad, palette, automatic view) against ``Plotter.add_mesh`` +
  ``screenshot`` of the same ``PolyData``;
* three orthogonal slices of the 128^3 ``sphere`` dataset:
  ``viz.screenshot(field)`` against ``slice_orthogonal`` + ``add_mesh``.

The ratio is our overhead: converting to VTK, the axes, the colour bar.
Target: at most 2 x pyvista's own time. The notes give the share of
pixels drawn in each picture (both must draw the object).
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Row, interleaved

SIZE = (640, 480)


def _plain(dataset, **kwargs):
    import pyvista as pv

    p = pv.Plotter(off_screen=True, window_size=SIZE)
    p.set_background("white")
    p.add_mesh(dataset, **kwargs)
    image = p.screenshot(return_img=True)
    p.close()
    return image


def _drawn(image) -> float:
    return round(float(np.mean(np.any(np.asarray(image)[..., :3] != 255, axis=-1))), 3)


def run(quick: bool = False) -> list[Row]:
    import pyvista as pv

    from volvis_ref import viz
    from volvis_ref.datasets import sphere
    from volvis_ref.mesh import Mesh

    repeat = 3 if quick else 5
    poly = pv.Sphere(radius=1.0, theta_resolution=200, phi_resolution=200)
    mesh = Mesh.from_pyvista(poly)
    field = sphere(shape=(64, 64, 64) if quick else (128, 128, 128))
    image = field.to_pyvista()
    c = field.bounds.mean(axis=1)

    rows = []
    t = interleaved({"ours": lambda: viz.screenshot(mesh, window_size=SIZE),
                     "pyvista": lambda: _plain(poly, color="#E69F00")}, repeat=repeat)
    rows.append(Row("viz", f"screenshot of a sphere mesh, {mesh.n_faces} faces, 640x480",
                    "pyvista Plotter.add_mesh + screenshot", t["ours"], t["pyvista"],
                    target=2.0,
                    notes={"drawn share (ours)": _drawn(viz.screenshot(mesh, window_size=SIZE)),
                           "drawn share (pyvista)": _drawn(_plain(poly, color="#E69F00"))}))
    slices = lambda: _plain(image.slice_orthogonal(x=c[0], y=c[1], z=c[2]),  # noqa: E731
                            cmap="viridis", lighting=False)
    t = interleaved({"ours": lambda: viz.screenshot(field, window_size=SIZE),
                     "pyvista": slices}, repeat=repeat)
    rows.append(Row("viz", f"three slices of a {field.shape[0]}^3 field, 640x480",
                    "pyvista slice_orthogonal + add_mesh + screenshot", t["ours"], t["pyvista"],
                    target=2.0,
                    notes={"drawn share (ours)": _drawn(viz.screenshot(field, window_size=SIZE)),
                           "drawn share (pyvista)": _drawn(slices())}))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
