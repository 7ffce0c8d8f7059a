"""Marching cubes against scikit-image, VTK Flying Edges and PyMCubes.

Problems: the 256^3 float32 gyroid ``sin(6x)cos(6y) + sin(6y)cos(6z) +
sin(6z)cos(6x)`` on ``[-1, 1]^3`` at level 0 (``vr.datasets.gyroid``; its
formula is checked against a direct evaluation), and a 256^3 sphere
(signed distance, radius 0.8).

Anchors, in the same process on the same data:

* ``skimage.measure.marching_cubes`` (Lewiner, with normals);
  target: ``topological`` at most 0.33 x its time;
* VTK Flying Edges (pyvista ``ImageData.contour([level],
  method="flying_edges")``, which interpolates the scalars but computes no
  normals); targets: ``topological`` at most 1.0 x, ``lorensen`` at most
  0.8 x;
* PyMCubes (``mcubes.marching_cubes``, no normals), no target.

Ours is timed with its defaults (normals computed); a note gives the time
without normals. Peak memory: each implementation runs once in a fresh
subprocess; the peak resident set (``VmHWM``, reset after the imports and the
warm-up) minus the resident set before the data were made, i.e. input,
output and temporaries. Target for ours: at most 2 x (input + output).
The load average is reported since the machine is shared.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from benchmarks._harness import Row, timeit

_MEMORY = r"""
import json, sys
import numpy as np

def rss():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024

def hwm():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024

name, problem, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
import volvis_ref as vr
from benchmarks.bench_contour3d import _implementations, _volume
impl = _implementations()[name]
impl(_volume(problem, 8)[0])                       # imports, compiled code
base = rss()
vol, level = _volume(problem, n)
try:
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
except OSError:
    pass
out = impl(vol)
peak = hwm()
print(json.dumps(dict(peak=peak - base, input=vol.nbytes, output=int(out))))
"""


def _volume(problem: str, n: int):
    import volvis_ref as vr

    if problem == "gyroid":
        field = vr.datasets.gyroid(shape=(n,) * 3)
    else:
        field = vr.datasets.sphere(shape=(n,) * 3)
    return np.ascontiguousarray(field.values.copy()), 0.0


def _check_gyroid(n: int = 16) -> bool:
    import volvis_ref as vr

    x = np.linspace(-1.0, 1.0, n)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    f = (np.sin(6 * X) * np.cos(6 * Y) + np.sin(6 * Y) * np.cos(6 * Z)
         + np.sin(6 * Z) * np.cos(6 * X))
    return bool(np.allclose(vr.datasets.gyroid(shape=(n,) * 3, dtype=np.float64).values, f,
                            atol=1e-12))


def _nbytes(*arrays) -> int:
    return int(sum(np.asarray(a).nbytes for a in arrays))


def _implementations():
    """name -> fn(volume) returning the output size in bytes (level 0)."""

    def ours(method, normals=True):
        def run(vol):
            from volvis_ref.contour import marching_cubes

            m = marching_cubes(vol, 0.0, method=method, normals=normals)
            return _nbytes(m.vertices, m.faces) + (0 if m.normals is None else m.normals.nbytes)
        return run

    def skimage(vol):
        from skimage import measure

        v, f, n, val = measure.marching_cubes(vol, 0.0)
        return _nbytes(v, f, n, val)

    def vtk(vol):
        import pyvista as pv

        grid = pv.ImageData(dimensions=vol.shape)
        grid.point_data["f"] = vol.ravel(order="F")
        out = grid.contour([0.0], scalars="f", method="flying_edges")
        return _nbytes(out.points, out.faces)

    def pymcubes(vol):
        import mcubes

        v, f = mcubes.marching_cubes(vol, 0.0)
        return _nbytes(v, f)

    return {"topological": ours("topological"), "lorensen": ours("lorensen"),
            "topological-no-normals": ours("topological", False),
            "skimage": skimage, "vtk": vtk, "pymcubes": pymcubes}


def _peak_memory(name: str, problem: str, n: int) -> dict | None:
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    try:
        out = subprocess.run([sys.executable, "-c", _MEMORY, name, problem, str(n)],
                             capture_output=True, text=True, timeout=600, env=env,
                             cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        return json.loads(out.stdout.strip().splitlines()[-1])
    except (subprocess.SubprocessError, ValueError, IndexError):
        return None


def _mib(x) -> str:
    return f"{x / 2**20:.0f} MiB"


def run(quick: bool = False) -> list[Row]:
    import pyvista as pv
    from skimage import measure

    from volvis_ref.contour import marching_cubes

    try:
        import mcubes
    except ImportError:                      # the "bench" extra is not installed
        mcubes = None

    n = 96 if quick else 256
    repeat = 3 if quick else 5
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = []
    for problem in ("gyroid", "sphere"):
        vol, level = _volume(problem, n)
        label = f"{problem} {n}^3 float32, level 0"
        topo = timeit(lambda: marching_cubes(vol, level), repeat=repeat)
        lor = timeit(lambda: marching_cubes(vol, level, method="lorensen"), repeat=repeat)
        bare = timeit(lambda: marching_cubes(vol, level, normals=False), repeat=repeat)
        sk = timeit(lambda: measure.marching_cubes(vol, level), repeat=repeat)
        grid = pv.ImageData(dimensions=vol.shape)
        grid.point_data["f"] = vol.ravel(order="F")
        fe = timeit(lambda: grid.contour([level], scalars="f", method="flying_edges"),
                    repeat=repeat)
        mesh = marching_cubes(vol, level)
        fe_out = grid.contour([level], scalars="f", method="flying_edges")
        v_sk, f_sk, _, _ = measure.marching_cubes(vol, level)
        mem = {name: _peak_memory(name, problem, n)
               for name in ("topological", "lorensen", "skimage", "vtk", "pymcubes")
               if name != "pymcubes" or mcubes is not None}

        def memnote(name):
            m = mem.get(name)
            if not m:
                return "n/a"
            return f"{_mib(m['peak'])} (input {_mib(m['input'])}, output {_mib(m['output'])})"

        ours_mem = mem.get("topological")
        within = (None if not ours_mem else
                  ours_mem["peak"] <= 2 * (ours_mem["input"] + ours_mem["output"]))
        common = {"load average": load, "faces": mesh.n_faces, "vertices": mesh.n_vertices,
                  "watertight": mesh.is_watertight() if problem == "sphere" else "n/a",
                  "ours without normals (s)": f"{bare.median:.4f}",
                  "lorensen (s)": f"{lor.median:.4f}",
                  "peak ours": memnote("topological"),
                  "peak <= 2 x (input + output)": within}
        if problem == "gyroid":
            common["gyroid formula checked"] = _check_gyroid()
        rows.append(Row("contour3d", label + ", topological", "skimage.measure.marching_cubes",
                        topo, sk, target=0.33,
                        notes={**common, "skimage faces": len(f_sk),
                               "peak skimage": memnote("skimage")}))
        rows.append(Row("contour3d", label + ", topological", "VTK Flying Edges", topo, fe,
                        target=1.0,
                        notes={"VTK faces": int(fe_out.n_cells), "peak VTK": memnote("vtk"),
                               "load average": load}))
        rows.append(Row("contour3d", label + ", lorensen", "VTK Flying Edges", lor, fe,
                        target=0.8, notes={"peak lorensen": memnote("lorensen"),
                                           "load average": load}))
        if mcubes is not None:
            pm = timeit(lambda: mcubes.marching_cubes(vol, level), repeat=repeat)
            rows.append(Row("contour3d", label + ", topological", "PyMCubes", topo, pm,
                            notes={"peak PyMCubes": memnote("pymcubes"),
                                   "load average": load}))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
