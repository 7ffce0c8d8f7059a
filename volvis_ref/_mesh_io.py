"""Triangle meshes in and out of PLY, OBJ, STL and VTP files, through VTK.

The format is chosen by the file's extension (case-insensitive). Coordinates
are written as they are: the mesh's ``[i, j, k]`` axes are the file's x, y, z.

What each format keeps
----------------------
``.ply``
    Vertices and faces, and per-vertex normals when the mesh has them.
    Coordinates and normals are stored as float32 (VTK's PLY writer), faces
    as int32 indices. Binary (little-endian) or ASCII.
``.obj``
    Vertices, faces and normals (``vn`` lines, one per vertex), always as
    text (``binary`` is ignored) with enough digits that float64 vertices
    come back exactly; VTK's OBJ reader keeps normals as float32.
``.stl``
    A triangle soup: each facet stores its own three corners as float32 and
    a facet normal computed by the writer; vertex normals, vertex sharing
    and vertices that no face uses are lost, and a mesh without faces cannot
    be written. On loading, corners with exactly equal coordinates are
    merged into one vertex (numbered in order of first use), so a closed
    surface comes back closed with the same Euler characteristic; facets
    that become degenerate (two corners equal in float32) are kept.
    (``pyvista.read`` merges too, with ``vtkSTLReader``'s point locator, but
    drops those facets.)
``.vtp``
    VTK XML poly data: everything (float64 vertices and normals, faces),
    exactly. Binary (compressed, appended) or ASCII.

Loading gives float64 vertices and normals and int64 faces. Polygons with
more than three corners and triangle strips are triangulated (by
``vtkTriangleFilter``); lines and vertex cells are ignored. Per-vertex normals
are taken from the point-data array ``"Normals"`` when the file has one.
Mesh has no colours, so colours in a file are ignored.

Saving writes to a temporary file in the same folder and renames it, so a
reader never sees half a file and a failed write leaves no file behind.
"""

from __future__ import annotations

import errno
import os
import re
from pathlib import Path

import numpy as np

from volvis_ref._validate import describe
from volvis_ref.mesh import Mesh, _weld

__all__ = ["save_mesh", "load_mesh", "SUPPORTED_MESH_EXTENSIONS"]

#: Extensions understood by :func:`save_mesh` and :func:`load_mesh`.
SUPPORTED_MESH_EXTENSIONS = (".ply", ".obj", ".stl", ".vtp")

_FORMAT_NAMES = {".ply": "PLY", ".obj": "OBJ", ".stl": "STL", ".vtp": "VTK XML poly data"}


def _path(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {describe(path)}")
    return Path(path)


def _extension(path: Path) -> str:
    ext = path.suffix.lower()
    if ext not in SUPPORTED_MESH_EXTENSIONS:
        raise ValueError(
            f"{path}: unknown mesh extension {path.suffix!r}; supported extensions are "
            + ", ".join(SUPPORTED_MESH_EXTENSIONS))
    return ext


# --------------------------------------------------------------------------- saving
def save_mesh(path, mesh, *, binary: bool = True) -> Path:
    """Write a triangle mesh to a ``.ply``, ``.obj``, ``.stl`` or ``.vtp`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension chooses the format (see the module notes for
        what each keeps). An existing file is replaced.
    mesh : Mesh
        The mesh to write; it is not modified.
    binary : bool, keyword-only
        Binary (default) or text file, for PLY, STL and VTP. OBJ is always
        text.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    TypeError
        ``path`` is not a path, ``mesh`` not a :class:`Mesh`, ``binary`` not
        a bool.
    ValueError
        Unknown extension, or a mesh VTK cannot write in that format (PLY and
    OBJ need vertices, STL needs faces; VTP takes an empty mesh). Nothing
    is written.
    FileNotFoundError
        The target folder does not exist.
    OSError
        VTK could not write the file (nothing is left behind).
    """
    path = _path(path)
    ext = _extension(path)
    if not isinstance(mesh, Mesh):
        raise TypeError(f"mesh must be a volvis_ref.mesh.Mesh, got {describe(mesh)}")
    if not isinstance(binary, (bool, np.bool_)):
        raise TypeError(f"binary must be a bool, got {describe(binary)}")
    if not path.parent.is_dir():
        raise FileNotFoundError(errno.ENOENT, f"the folder {path.parent} does not exist",
                                str(path))
    writer = _writer(ext, bool(binary))
    if ext != ".vtp" and (mesh.n_faces if ext == ".stl" else mesh.n_vertices) == 0:
        what = "faces" if ext == ".stl" else "vertices"
        raise ValueError(f"mesh has no {what}; VTK cannot write it as {_FORMAT_NAMES[ext]} "
                         "(save an empty mesh as .vtp)")
    poly = mesh.to_pyvista()
    if mesh.normals is not None:
        if ext == ".ply":  # VTK's PLY writer takes float32 normals only
            poly.point_data["Normals"] = mesh.normals.astype(np.float32)
        poly.GetPointData().SetActiveNormals("Normals")  # PLY and OBJ write active normals
    writer.SetInputData(poly)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{ext}")
    writer.SetFileName(str(tmp))
    messages = _watch(writer)
    try:
        detail = _failure(writer.Write(), messages)
        if detail is None and not tmp.is_file():
            detail = "no file was written"
        if detail is not None:
            raise OSError(f"{path}: cannot write {_FORMAT_NAMES[ext]} ({detail})")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _writer(ext: str, binary: bool):
    if ext == ".ply":
        from vtkmodules.vtkIOPLY import vtkPLYWriter

        writer = vtkPLYWriter()
        writer.SetFileType(2 if binary else 1)  # VTK_BINARY, VTK_ASCII
        writer.SetDataByteOrderToLittleEndian()
        return writer
    if ext == ".obj":
        from vtkmodules.vtkIOGeometry import vtkOBJWriter

        return vtkOBJWriter()
    if ext == ".stl":
        from vtkmodules.vtkIOGeometry import vtkSTLWriter

        writer = vtkSTLWriter()
        writer.SetFileType(2 if binary else 1)
        return writer
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    writer = vtkXMLPolyDataWriter()
    if binary:
        writer.SetDataModeToAppended()
        writer.EncodeAppendedDataOff()
    else:
        writer.SetDataModeToAscii()
    return writer


def _watch(algorithm) -> list[tuple[str, str]]:
    """Collect what ``algorithm`` and its executive report, as ``(kind, text)``
    with ``kind`` ``"error"`` or ``"warning"``, instead of printing it."""
    from vtkmodules.util.misc import calldata_type
    from vtkmodules.util.vtkConstants import VTK_STRING

    messages: list[tuple[str, str]] = []

    def observer(kind):
        @calldata_type(VTK_STRING)
        def on_event(_obj, _event, text):
            text = " ".join(str(text).split())
            text = re.sub(r"^(ERROR|Warning): In \S+, line \d+ \S+ \(0x[0-9a-f]+\): ", "", text)
            messages.append((kind, text[:300]))
        return on_event

    for source in (algorithm, algorithm.GetExecutive()):
        source.AddObserver("ErrorEvent", observer("error"))
        source.AddObserver("WarningEvent", observer("warning"))
    return messages


def _failure(ok: int, messages: list[tuple[str, str]]) -> str | None:
    """Why a VTK reader or writer failed (its first message), or None."""
    if ok == 1 and all(kind != "error" for kind, _ in messages):
        return None
    return messages[0][1] if messages else "VTK reported a failure"


# --------------------------------------------------------------------------- loading
def load_mesh(path) -> Mesh:
    """Read a triangle mesh from a ``.ply``, ``.obj``, ``.stl`` or ``.vtp`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its extension chooses the format.

    Returns
    -------
    Mesh
        float64 vertices (and normals, where the file has them), int64
        faces. Polygons are triangulated; an STL file's corners are merged
        where their coordinates are exactly equal (see the module notes).

    Raises
    ------
    TypeError
        ``path`` is not a path.
    ValueError
        Unknown extension, or a file VTK cannot read as that format, or one
        with non-finite coordinates.
    FileNotFoundError
        No such file.
    """
    path = _path(path)
    ext = _extension(path)
    if not path.is_file():
        raise FileNotFoundError(errno.ENOENT, "no such mesh file", str(path))
    poly = _read(path, ext)
    try:
        mesh = Mesh.from_pyvista(poly)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: not a valid triangle mesh ({exc})") from None
    if ext == ".stl":
        mesh = _merge_equal_vertices(mesh)
    return mesh


def _read(path: Path, ext: str):
    import pyvista as pv

    if ext == ".ply":
        from vtkmodules.vtkIOPLY import vtkPLYReader

        reader = vtkPLYReader()
    elif ext == ".obj":
        from vtkmodules.vtkIOGeometry import vtkOBJReader

        reader = vtkOBJReader()
    elif ext == ".stl":
        from vtkmodules.vtkIOGeometry import vtkSTLReader

        reader = vtkSTLReader()
        reader.MergingOff()  # the corners are merged exactly by _merge_equal_vertices
    else:
        from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

        reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    messages = _watch(reader)
    detail = _failure(reader.GetExecutive().Update(), messages)
    if detail is not None:
        raise ValueError(f"{path}: cannot read as {_FORMAT_NAMES[ext]} ({detail})")
    return pv.wrap(reader.GetOutput())


def _merge_equal_vertices(mesh: Mesh) -> Mesh:
    """Merge vertices with exactly equal coordinates, keeping every face.

    Merged vertices are numbered in the order of their first occurrence;
    normals (if any) are those of the first occurrence.
    """
    v = mesh.vertices
    if v.shape[0] == 0:
        return mesh
    group = _weld.equal_positions(v)
    keep = np.sort(_weld.lowest_index(group))
    n_groups = keep.shape[0]
    rank = np.empty(n_groups, dtype=np.int64)
    rank[group[keep]] = np.arange(n_groups, dtype=np.int64)
    normals = None if mesh.normals is None else mesh.normals[keep]
    return Mesh(v[keep], rank[group][mesh.faces], normals=normals)
