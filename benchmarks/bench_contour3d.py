"""Marching cubes against scikit-image, VTK Flying Edges and PyMCubes.

Problems:

* the 256^3 float32 gyroid ``sin(6x)cos(6y) + sin(6y)cos(6z) +
  sin(6z)cos(6x)`` on ``[-1, 1]^3`` at level 0 (``vr.datasets.gyroid``; its
  formula is checked against a direct evaluation), and a 256^3 sphere
  (signed distance, radius 0.8);
* a real MRI: the MNI ICBM152 2009a T1 template (``vr.datasets.mni152()``,
  197 x 233 x 189, uint8 intensities as float32, 0 outside the brain) at
  isovalues 40, 80 and 150 (many small components, noise, plateaus where
  samples equal the level exactly).

Anchors, in the same process on the same data:

* ``skimage.measure.marching_cubes`` (Lewiner, with normals), synthetic
  problems; target: ``topological`` at most 0.33 x its time;
* VTK Flying Edges (pyvista ``ImageData.contour([level],
  method="flying_edges")``, which interpolates the scalars but computes no
  normals), run with the fastest SMP backend this VTK build offers: every
  available backend of ``vtkSMPTools`` ("Sequential", "STDThread", "TBB",
  "OpenMP"; ``SetBackend`` says which exist), with as many threads as numba
  uses, contours the MRI at its three levels in interleaved rounds, and the
  one with the smallest median is set for every row (named in the anchor,
  all medians in the notes). Targets: ``topological`` at most 1.0 x;
  ``lorensen`` at most 0.8 x on the synthetic problems, 0.6 x on the MRI;
* PyMCubes (``mcubes.marching_cubes``, no normals), no target.

Ours is timed with its defaults (normals computed); a note gives the time
without normals. Peak memory (synthetic problems): each implementation runs
once in a fresh subprocess; the peak resident set (``VmHWM``, reset after the
imports and the warm-up) minus the resident set before the data were made,
i.e. input, output and temporaries (VTK's with its default SMP backend).
Target for ours: at most 2 x (input + output). Ours and the anchors are timed
in interleaved rounds (one call of each per round, after one warm-up call
each), so that they see the same load of the shared machine; the load average
and the range of the runs are reported.
"""

from __future__ import annotations

import datetime
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from benchmarks._harness import Row, interleaved, timeit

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


_BACKENDS = ("Sequential", "STDThread", "TBB", "OpenMP")


def _vtk_backends() -> list[str]:
    """The vtkSMPTools backends this VTK build has (``SetBackend`` returns
    whether it worked; the warning VTK prints on stderr about a missing one
    is discarded)."""
    import vtk

    smp = vtk.vtkSMPTools
    before = smp.GetBackend()
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            found = [name for name in _BACKENDS
                     if smp.SetBackend(name) and smp.GetBackend() == name]
            smp.SetBackend(before)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return found


def _fastest_backend(grids_levels, *, threads: int, repeat: int):
    """Pick the fastest vtkSMPTools backend for Flying Edges and leave it set.

    Every available backend (with ``threads`` threads) contours every
    ``(grid, level)`` of ``grids_levels`` once per round, the backends
    interleaved round by round so that they see the same load of the shared
    machine; the backend with the smallest median total wins. Returns
    ``(name, threads, notes)``: its name, the number of threads it uses, a
    note with every backend's median. The caller restores the previous
    backend.
    """
    import vtk

    smp = vtk.vtkSMPTools
    names = _vtk_backends()
    runs = {name: [] for name in names}
    for r in range(repeat + 1):                   # round 0: warm-up
        for name in names:
            smp.SetBackend(name)
            smp.Initialize(threads)
            t0 = time.perf_counter()
            for grid, level in grids_levels:
                grid.contour([level], scalars="f", method="flying_edges")
            if r:
                runs[name].append(time.perf_counter() - t0)
    medians = {name: statistics.median(v) for name, v in runs.items()}
    best = min(medians, key=medians.get)
    smp.SetBackend(best)
    smp.Initialize(threads)
    notes = ", ".join(f"{k} {v:.4f} s" for k, v in medians.items())
    return best, (1 if best == "Sequential" else smp.GetEstimatedNumberOfThreads()), notes


def _flying_edges_grid(vol):
    import pyvista as pv

    grid = pv.ImageData(dimensions=vol.shape)
    grid.point_data["f"] = vol.ravel(order="F")
    return grid


def _faults_per_call(fn, calls: int = 5) -> float:
    """Minor page faults per call of ``fn`` after a warm-up call: pages of memory
    the process touches afresh (the allocator gave them back to the system)."""
    import resource

    fn()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(calls):
        fn()
    return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / calls


def _thread_word(n: int) -> str:
    return f"{n} thread" + ("" if n == 1 else "s")


def _spread(t) -> str:
    return f"{min(t.runs):.4f}-{max(t.runs):.4f}"


def run(quick: bool = False) -> list[Row]:
    import numba
    from skimage import measure

    import volvis_ref as vr
    from volvis_ref.contour import marching_cubes

    try:
        import mcubes
    except ImportError:                      # the "bench" extra is not installed
        mcubes = None

    n = 96 if quick else 256
    repeat = 3 if quick else 5
    threads = int(numba.config.NUMBA_NUM_THREADS)
    today = datetime.date.today().isoformat()    # RESULTS.md merges tables of several days
    rows = []

    # the real MRI at three isovalues; Flying Edges on the SMP backend that is
    # fastest on it, the same backend for every row
    import vtk

    smp_before = vtk.vtkSMPTools.GetBackend()
    mri = vr.datasets.mni152()
    vol = np.ascontiguousarray(mri.values)
    grid = _flying_edges_grid(vol)
    mri_levels = (40.0, 80.0, 150.0)
    mri_repeat = 3 if quick else 11
    try:
        backend, fe_threads, fe_notes = _fastest_backend(
            [(grid, level) for level in mri_levels], threads=threads, repeat=mri_repeat)
        anchor = f"VTK Flying Edges ({backend}, {_thread_word(fe_threads)})"
        picked = (f"{backend} (fastest of vtkSMPTools' backends on the MNI152 rows, median "
                  f"of {mri_repeat} interleaved rounds of the three levels: {fe_notes})")
        for level in mri_levels:
            load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
            label = (f"MNI152 T1 {'x'.join(map(str, vol.shape))} float32 (uint8 data), "
                     f"level {level:g}")
            t = interleaved({
                "topological": lambda: marching_cubes(vol, level),
                "lorensen": lambda: marching_cubes(vol, level, method="lorensen"),
                "no normals": lambda: marching_cubes(vol, level, normals=False),
                "vtk": lambda: grid.contour([level], scalars="f", method="flying_edges")},
                repeat=mri_repeat)
            mesh = marching_cubes(vol, level)
            fe_faces = int(grid.contour([level], scalars="f", method="flying_edges").n_cells)
            faults = {name: _faults_per_call(fn) for name, fn in (
                ("lorensen", lambda: marching_cubes(vol, level, method="lorensen")),
                ("VTK", lambda: grid.contour([level], scalars="f", method="flying_edges")))}
            common = {"VTK SMP backend": picked, "measured": today, "load average": load,
                      "timed interleaved, runs": mri_repeat, "runs VTK (s)": _spread(t["vtk"]),
                      "page faults per call lorensen/VTK": "{lorensen:.0f}/{VTK:.0f}".format(
                          **faults)}
            rows.append(Row("contour3d", label + ", topological", anchor, t["topological"],
                            t["vtk"], target=1.0,
                            notes={**common, "runs ours (s)": _spread(t["topological"]),
                                   "faces": mesh.n_faces, "vertices": mesh.n_vertices,
                                   "VTK faces": fe_faces,
                                   "ours without normals (s)": f"{t['no normals'].median:.4f}"}))
            rows.append(Row("contour3d", label + ", lorensen", anchor, t["lorensen"], t["vtk"],
                            target=0.6,
                            notes={**common, "runs ours (s)": _spread(t["lorensen"])}))

        for problem in ("gyroid", "sphere"):
            load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
            vol, level = _volume(problem, n)
            label = f"{problem} {n}^3 float32, level 0"
            grid = _flying_edges_grid(vol)
            t = interleaved({
                "topological": lambda: marching_cubes(vol, level),
                "lorensen": lambda: marching_cubes(vol, level, method="lorensen"),
                "no normals": lambda: marching_cubes(vol, level, normals=False),
                "skimage": lambda: measure.marching_cubes(vol, level),
                "vtk": lambda: grid.contour([level], scalars="f", method="flying_edges")},
                repeat=repeat)
            fe_faces = int(grid.contour([level], scalars="f", method="flying_edges").n_cells)
            topo, lor, fe = t["topological"], t["lorensen"], t["vtk"]
            mesh = marching_cubes(vol, level)
            v_sk, f_sk, _, _ = measure.marching_cubes(vol, level)
            mem = {name: _peak_memory(name, problem, n)
                   for name in ("topological", "lorensen", "skimage", "vtk", "pymcubes")
                   if name != "pymcubes" or mcubes is not None}

            def memnote(name):
                m = mem.get(name)
                if not m:
                    return "n/a"
                return (f"{_mib(m['peak'])} (input {_mib(m['input'])}, "
                        f"output {_mib(m['output'])})")

            ours_mem = mem.get("topological")
            within = (None if not ours_mem else
                      ours_mem["peak"] <= 2 * (ours_mem["input"] + ours_mem["output"]))
            common = {"measured": today, "load average": load, "faces": mesh.n_faces,
                      "vertices": mesh.n_vertices,
                      "watertight": mesh.is_watertight() if problem == "sphere" else "n/a",
                      "ours without normals (s)": f"{t['no normals'].median:.4f}",
                      "lorensen (s)": f"{lor.median:.4f}",
                      "peak ours": memnote("topological"),
                      "peak <= 2 x (input + output)": within}
            if problem == "gyroid":
                common["gyroid formula checked"] = _check_gyroid()
            rows.append(Row("contour3d", label + ", topological",
                            "skimage.measure.marching_cubes", topo, t["skimage"], target=0.33,
                            notes={**common, "skimage faces": len(f_sk),
                                   "peak skimage": memnote("skimage")}))
            rows.append(Row("contour3d", label + ", topological", anchor, topo, fe,
                            target=1.0,
                            notes={"VTK faces": fe_faces, "peak VTK": memnote("vtk"),
                                   "VTK SMP backend": picked, "measured": today,
                                   "load average": load}))
            rows.append(Row("contour3d", label + ", lorensen", anchor, lor, fe,
                            target=0.8, notes={"peak lorensen": memnote("lorensen"),
                                               "VTK SMP backend": picked, "measured": today,
                                               "load average": load}))
            if mcubes is not None:
                pm = timeit(lambda: mcubes.marching_cubes(vol, level), repeat=repeat)
                rows.append(Row("contour3d", label + ", topological", "PyMCubes", topo, pm,
                                notes={"peak PyMCubes": memnote("pymcubes"),
                                       "load average": load}))
    finally:
        vtk.vtkSMPTools.SetBackend(smp_before)
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
