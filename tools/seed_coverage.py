"""Write docs/seed-coverage.md: each item of the two seeds, where it is taught.

``python tools/seed_coverage.py`` finds, for every item below, the first cell of the
named lesson (``lessons/source``) that contains its phrase, and writes the table with
that cell's index. tests/test_seed_coverage.py checks the table against the notebooks
and the assignments, so a moved cell or a renamed task shows up as a failing test;
rerun this script after editing a lesson.
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SEED = "`../shared/seeds/000_dbb2265e7386f7b2.txt` (volume visualization)"

#: (seed item, lesson, phrase the teaching cell contains, grading task or "")
ITEMS = [
    ("Data wrangling, problem 1: visualizations need data (synthetic, files, a real scan)",
     "00", "## Problem 1 — Get the data", ""),
    ("A real scan and its header: shape, spacing, origin from a NIfTI file",
     "00", "### A real scan: an MRI in a NIfTI file", "volume-data:index_to_physical"),
    ("Problem 2: data has extra information: filter it", "00", "## Problem 2",
     "volume-data:downsample_mean"),
    ("Problem 3: data is dirty: clean it up", "00", "## Problem 3", "volume-data:clean_volume"),
    ("Problem 3: wrong byte order", "00", "### Wrong byte order", "volume-data:swap_byte_order"),
    ("Problem 4: data isn't in the same place: combine it", "00", "## Problem 4",
     "volume-data:resample"),
    ("Problem 5: data isn't structured correctly: reorder, map, nest it", "00", "## Problem 5", ""),
    ("Fields: scalar, vector, tensor (order 0, 1, 2+)", "00",
     "## What is stored at each point: scalar, vector and tensor fields", ""),
    ("Volume visualization: slice images (MPR), indirect (isosurfaces, SSD), direct (DVR)",
     "00", "### Three ways to look at a volume", ""),
    ("Grids: geometry (points) and topology (cells); storage by grid type", "01",
     "## Geometry and topology", ""),
    ("Grid type: scattered", "01", "## Scattered points", ""),
    ("Grid type: uniform", "01", "## Uniform grids", "grids:uniform_points"),
    ("Grid type: rectilinear", "01", "## Rectilinear grids", "grids:locate_rectilinear"),
    ("Grid type: structured (cells of a lattice)", "01",
     "## Cells: the topology of a structured grid", "grids:quad_cells"),
    ("Grid type: unstructured", "01", "## Unstructured grids", "grids:barycentric"),
    ("Voxel vs cell model", "01", "## Voxel model and cell model", ""),
    ("Scalar data is discrete: nearest-neighbour interpolation", "02",
     "### Exercise 2 — nearest neighbour in 1D", "interpolation:nearest_1d"),
    ("Linear interpolation", "02", "### Exercise 3 — linear interpolation in 1D",
     "interpolation:linear_1d"),
    ("Dimensions of data: 2D (bilinear)", "02", "## 2. Two dimensions", "interpolation:bilinear"),
    ("Dimensions of data: 3D (trilinear)", "02", "## 3. Three dimensions",
     "interpolation:trilinear"),
    ("Other schemes: polynomial interpolation", "02", "one polynomial through all the samples", ""),
    ("Other schemes: splines", "02", "## 4. Cubic reconstruction", "interpolation:cubic_1d"),
    ("Isolines (2D): the topographical map", "03", "contour lines of a terrain", ""),
    ("Figure 2.4: the +/- grid (positive when s >= isovalue)", "03", "## Step 1: the $\\pm$ grid",
     "marching-squares:ms_case_index"),
    ("Isocontour vertices by linear interpolation on the edge", "03",
     "## Step 2: where on the edge?", "marching-squares:ms_edge_vertex"),
    ("The 16-entry lookup table, built on the unit square", "03", "## Step 3: 16 configurations",
     "marching-squares:ms_case_index"),
    ("Properties 1-4 of the isocontour (incl. strictly positive edges)", "03",
     "Wenger's properties", ""),
    ("Ambiguous configurations (figures 2.12, 2.13) and the asymptotic decider", "03",
     "## Ambiguous configurations", "marching-squares:asymptotic_decider"),
    ("Topologically distinct isocontours from one grid; 1-manifolds either way", "03",
     "## Topologically distinct isolines from one grid", "marching-squares:marching_squares"),
    ("Isosurfaces (3D); several isosurfaces at once", "04", "## Several isosurfaces at once", ""),
    ("Marching cubes [Lorensen and Cline 1987]: classify, bit string, table", "04",
     "### Exercise 1: the case index of every cube", "marching-cubes:mc_case_index"),
    ("256 configurations, 22 distinct ones (figure 2.16): rotation and reflection", "04",
     "## 256 cases: how many classes?", ""),
    ("The isosurface lookup table on the unit cube", "04", "## The lookup table", ""),
    ("Vertex on the edge: alpha = (sigma - s_p) / (s_q - s_p)", "04",
     "### Exercise 2: the vertex on an edge", "marching-cubes:mc_edge_vertex"),
    ("The marching cubes algorithm, cell by cell", "04", "### Exercise 3: a whole marching cubes",
     "marching-cubes:marching_cubes"),
    ("Compute gradients (normals)", "04", "## Normals: the gradient in physical space", ""),
    ("Closed-manifold conditions", "04", "## What a correct isosurface must be",
     "marching-cubes:marching_cubes_asymptotic"),
    ("Incompatible choices leave holes (figure 2.17)", "04",
     "## Incompatible choices make holes", ""),
    ("The asymptotic decider [Nielson and Hamann 1991] (figure 2.18)", "04",
     "### Exercise 4: the asymptotic decider", "marching-cubes:face_saddle_decider"),
    ("Multiple isosurfaces: occlusion, transparency, how to choose isovalues", "04",
     "### How to choose the isovalues", ""),
    ("Direct volume rendering vs isosurfacing: why", "06", "DVR computes each pixel", ""),
    ("Image order (ray casting) and object order", "06", "## 1. Image order and object order", ""),
    ("Types of algorithms: ray casting, splatting, shear warp, texture-based", "06",
     "Four ways to render the same volume", ""),
    ("Ray casting: where a ray enters and leaves the volume", "06", "### Exercise 1",
     "volume-rendering:ray_box_intersection"),
    ("Approximate the volume-rendering integral: samples at regular intervals, trilinear",
     "06", "### Exercise 2: a sample between grid points", "volume-rendering:trilinear_sample"),
    ("Compositing: first (like isosurfacing)", "06", "### Exercise 3: first hit",
     "volume-rendering:ray_first_hit"),
    ("Compositing: maximum intensity projection", "06", "### Exercise 3: first hit",
     "volume-rendering:ray_mip"),
    ("Compositing: average (like X-rays)", "06", "### Exercise 3: first hit",
     "volume-rendering:ray_average"),
    ("Accumulation: the over operator, order is important", "06",
     "## 4. The over operator", "volume-rendering:over"),
    ("Accumulate along a ray", "06", "### Exercise 4: composite one ray",
     "volume-rendering:composite_ray"),
    ("Transfer functions: colour and opacity from the value", "07",
     "## 1. A 1D transfer function", "volume-rendering:tf_lookup"),
    ("Transfer function design: histograms", "07", "## 2. The histogram",
     "volume-rendering:log_histogram"),
    ("More attributes than the value: gradient magnitude; multidimensional TFs", "07",
     "## 5. A 2D transfer function", "volume-rendering:tf2d_rectangles"),
    ("Opacity per length: correction for the sample distance", "07",
     "opacity per length, not per sample",
     "volume-rendering:correct_opacity"),
]


def _cell(lesson: str, phrase: str) -> int:
    (path,) = (ROOT / "lessons" / "source").glob(f"{lesson}_*.ipynb")
    cells = json.loads(path.read_text())["cells"]
    for i, cell in enumerate(cells):
        if phrase.lower() in "".join(cell["source"]).lower():
            return i
    raise SystemExit(f"lesson {lesson}: no cell contains {phrase!r}")


RECON_SEED = "`../shared/seeds/001_f775589019ab8444.txt` (geometry reconstruction)"

#: The geometry-reconstruction seed, in its order: registration, meshing, contouring.
RECON_ITEMS = [
    ("The geometry reconstruction pipeline: scans, registration, meshing", "09",
     "The pipeline of the lecture", ""),
    ("RANSAC, sampling: feature point detection [Gelfand et al. 05, Huang et al. 06]", "08",
     "## 2. Feature points: where to look", ""),
    ("Correspondences from feature descriptors: m << O(n^2) candidate pairs", "08",
     "## 3. Correspondences from features", ""),
    ("Basic analysis: a valid triplet with probability p^3, in N trials 1 - (1 - p^3)^N", "08",
     "## 4. RANSAC: the analysis", "registration:ransac_trials"),
    ("Multiple matching: spanning tree based, iteration by iteration", "08",
     "### How the tree grows", ""),
    ("A single incorrect match can destroy everything", "08",
     "## 7. One wrong match destroys it", ""),
    ("Detecting inconsistent cycles (Zach, Klopschitz, Pollefeys, CVPR'10)", "08",
     "## 8. The cycle check saves it", "registration:compose_cycle"),
    ("Meshing: two approaches (computational geometry, implicit surfaces)", "09",
     "two families of reconstruction methods", ""),
    ("Power Crust (a): the medial axis and a maximal ball", "09",
     "## 2. Computational geometry: Voronoi diagram, poles and the Power Crust", ""),
    ("Power Crust (b): the Voronoi diagram and the poles; in 2D every Voronoi vertex is a pole, "
     "not in 3D", "09", "### Every Voronoi vertex is a pole in 2D, not in 3D", ""),
    ("Power Crust (c): inner and outer polar balls; balls at infinity become half-spaces "
     "(the box of far points)", "09", "box of far points", ""),
    ("Power Crust (d): the power diagram cells of the poles, labelled inner and outer", "09",
     "### Inside or outside?", "reconstruction:pole_is_inside"),
    ("Power Crust (e): the power crust and the power shape", "09",
     "### The power diagram, the power crust and the power shape", ""),
    ("Eigen Crust [Kolluri et al. 04]", "09",
     "## 5. Eigen Crust: labelling the poles by a spectral partition", ""),
    ("Eigencrust under outliers (against Power Crust and Poisson)", "09",
     "## 6. Three methods side by side: clean, noisy, outliers", ""),
    ("Point cloud to implicit surface: defining point-set surfaces [Amenta et al.]", "09",
     "## 3. Implicit surfaces (1): point-set surfaces", "reconstruction:mls_step"),
    ("Poisson [Kazhdan et al. 06]: V = sum over s of area(P_s) F_s N_s", "09",
     "## 4. Implicit surfaces (2): Poisson surface reconstruction", ""),
    ("Poisson: the area weights area(P_s)", "09", "What the area weights", ""),
    ("Poisson: solve the Poisson equation (Laplacian of chi = div V)", "09",
     "Your divergence at work", "reconstruction:divergence"),
    ("Contouring on a grid: input values and an isovalue, output a closed, manifold, "
     "non-intersecting polyline or mesh that separates", "04",
     "## What a correct isosurface must be", "marching-cubes:marching_cubes_asymptotic"),
    ("Equivalently, the zero contour after subtracting the isovalue", "03", "zero contour", ""),
    ("Primal methods (vertices on grid edges) and dual methods (vertices in grid cells)", "05",
     "## Primal vs dual", ""),
    ("Marching squares: one vertex per sign-changing edge, by linear interpolation", "03",
     "## Step 2: where on the edge?", "marching-squares:ms_edge_vertex"),
    ("Marching squares: connecting vertices, by a walk around the cell or a 2^4 = 16 case table",
     "03", "### Walking the cell, or looking it up", "marching-squares:ms_case_index"),
    ("Marching cubes: a closed manifold needs every mesh edge in two triangles, every vertex in "
     "a fan", "04", "### Exercise 5: a watertight marching cubes", "marching-cubes:marching_cubes"),
    ("Marching cubes: the 2^8 = 256 case look-up table", "04", "## The lookup table",
     "marching-cubes:mc_case_index"),
    ("Dual contouring (2D): one vertex per sign-changing cell (the centroid of the crossings), "
     "connected across sign-changing edges", "05", "## Surface nets",
     "dual-contouring:surface_nets_vertex"),
    ("Dual contouring (3D): a quad per sign-changing edge, no look-up table", "05",
     "## Faces: one quad per bipolar edge", "dual-contouring:dc_quads"),
    ("Duality: dual-contouring vertices and quads against marching-cubes polygons and vertices",
     "05", "## The duality of the two outputs", ""),
    ("Primal vs dual: manifold, look-up table, thin polygons, restricted to uniform grids", "05",
     "## The price: manifoldness", ""),
    ("DC on a quadtree (2D): cracks, and one polygon per minimal edge", "05",
     "### Cracks, and one polygon per minimal edge", ""),
    ("DC on an octree (3D), against DC on a uniform grid", "05", "### In 3D:", ""),
]

SEEDS = [(SEED, "volume-visualization", ITEMS),
         (RECON_SEED, "geometry-reconstruction", RECON_ITEMS)]


def main() -> None:
    lines = [
        "# Seed coverage: the two lectures, item by item",
        "",
        "One row per item of each seed, in the seed's order: the lesson",
        "(`lessons/source/NN_*.ipynb`) and the cell that teaches it (the phrase in backticks",
        "is in that cell), and the assignment task that grades it (`assignment:task`; a dash",
        "where the item is taught and shown but not graded). Rows are numbered through both",
        "tables. Generated by `python tools/seed_coverage.py`; `tests/test_seed_coverage.py`",
        "checks every row against the notebooks and the assignments.",
    ]
    n = 0
    for seed, title, items in SEEDS:
        lines += ["", f"## The {title} lecture: {seed}", "",
                  "| # | seed item | lesson | cell | taught at | graded by |",
                  "|---|---|---|---|---|---|"]
        for item, lesson, phrase, task in items:
            n += 1
            if "|" in item or "`" in phrase:
                raise SystemExit(f"row {n}: no '|' in an item, no backtick in a phrase: {item!r}")
            cell = _cell(lesson, phrase)
            lines.append(f"| {n} | {item} | {lesson} | {cell} | `{phrase}` | {task or '—'} |")
    (ROOT / "docs" / "seed-coverage.md").write_text("\n".join(lines) + "\n")
    print(f"wrote docs/seed-coverage.md: {n} rows")


if __name__ == "__main__":
    main()
