"""One real scan, shipped with the package: the MNI ICBM152 2009a T1 template of a brain.

The exception to the synthetic fields: no formula (``function`` is None),
the file's own grid (1 mm voxels, origin in MNI millimetres) and an
isovalue measured to show the surface of the brain. Nothing is downloaded.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from volvis_ref._validate import as_float_dtype
from volvis_ref.field import Field

__all__ = ["MNI152_PATH", "MNI152_BRAIN_LEVEL", "mni152"]


#: The NIfTI file that :func:`mni152` reads (shipped in the package, with its
#: copyright notice and citations in ``volvis_ref/data/NOTICE.txt``).
MNI152_PATH = (Path(__file__).resolve().parent.parent / "data"
               / "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz")

#: The isovalue of :func:`mni152` that shows the outer surface of the brain.
MNI152_BRAIN_LEVEL = 140.0


def mni152(*, dtype=np.float32) -> Field:
    """The MNI ICBM152 2009a T1 template: a real MRI of a brain, 197 x 233 x 189 voxels.

    The T1-weighted "ICBM 2009a non-linear symmetric" template of the McConnell
    Brain Imaging Centre: the average of MRI scans of 152 young adults,
    registered non-linearly to one another and made left-right symmetric. The
    skull and scalp are removed (every voxel outside the brain is 0), so the
    isosurfaces show the brain itself. It is read from the file
    :data:`MNI152_PATH` shipped with the package (copied unchanged from the
    nilearn wheel, ``nilearn/datasets/data/``; the template itself is published at
    http://www.bic.mni.mcgill.ca/ServicesAtlases/ICBM152NLin2009); nothing is
    downloaded.

    Parameters
    ----------
    dtype : float32 or float64
        Type of the returned values (the file stores uint8, converted exactly).

    Returns
    -------
    Field
        ``values[i, j, k]`` in the array order of the file, shape
        ``(197, 233, 189)``, C-ordered: ``i`` runs along +x (to the subject's
        right), ``j`` along +y (anterior), ``k`` along +z (superior), the RAS+
        axes of MNI space. ``spacing = (1, 1, 1)`` mm (the header's voxel
        sizes) and ``origin = (-98, -134, -72)`` mm (the translation of the
        file's affine), so ``origin + (i, j, k) * spacing`` is the MNI
        coordinate of the sample in millimetres; ``(0, 0, 0)`` is near the
        anterior commissure. ``name`` is ``"MNI ICBM152 2009a T1"``,
        ``function`` None. The same Field object is returned on every call
        with the same ``dtype`` (a Field is read-only).

        Intensities are integers in ``[0, 255]`` (arbitrary MRI units): 0
        outside the brain, cerebrospinal fluid about 25-120, grey matter about
        150-190, white matter about 205-235. Isovalues:

        * ``level = 140`` (:data:`MNI152_BRAIN_LEVEL`, the Field's
          ``level``): the boundary between grey matter and the fluid around
          it, i.e. the outer surface of the brain with its gyri and sulci.
          Marching cubes gives a closed surface (no boundary: where the
          bottom of the volume cuts the brain stem, no sample exceeds 57) of
          about 670,000 triangles, 98 % of them in one component, the rest
          in a few hundred small closed pieces.
        * about 200: the surface of the white matter.
        * below about 100: the edge of the brain mask, a smooth blob with
          staircase artefacts, open at the bottom below 57; there is no
          skin surface (the scalp was removed).

    Notes
    -----
    Licence: the template is Copyright (C) 1993-2009 Louis Collins, McConnell
    Brain Imaging Centre, Montreal Neurological Institute, McGill University,
    free to use, copy, modify and distribute for any purpose provided the
    copyright notice is kept; it comes with no warranty. The full notice is in
    ``volvis_ref/data/NOTICE.txt``, which must travel with the file.

    References
    ----------
    .. [1] V. S. Fonov, A. C. Evans, K. Botteron, C. R. Almli, R. C. McKinstry,
       D. L. Collins and the Brain Development Cooperative Group, "Unbiased
       average age-appropriate atlases for pediatric studies", NeuroImage
       54(1), pp. 313-327, 2011. :doi:`10.1016/j.neuroimage.2010.07.033`
    .. [2] V. S. Fonov, A. C. Evans, R. C. McKinstry, C. R. Almli and
       D. L. Collins, "Unbiased nonlinear average age-appropriate brain
       templates from birth to adulthood", NeuroImage 47(S1), S102, 2009.
       :doi:`10.1016/S1053-8119(09)70884-5`
    """
    dt = as_float_dtype(dtype)
    return _load_nifti(str(MNI152_PATH), dt.str, name="MNI ICBM152 2009a T1",
                       level=MNI152_BRAIN_LEVEL)


@functools.lru_cache(maxsize=4)
def _load_nifti(path: str, dtype: str, *, name: str, level: float | None) -> Field:
    """A 3D NIfTI file with an axis-aligned affine as a Field (cached: Fields are read-only).

    Only affines whose 3 x 3 part is diagonal with positive entries are read:
    then the array axes are the world axes, ``spacing`` is that diagonal (it
    must equal the header's voxel sizes) and ``origin`` the affine's
    translation. Any rotation, shear or flip is refused (``ValueError``),
    since honouring it would need resampling or reordering the array.
    """
    import nibabel as nib

    img = nib.load(path)
    if len(img.shape) != 3:
        raise ValueError(f"{path}: expected a 3D volume, got shape {img.shape}")
    affine = np.asarray(img.affine, dtype=np.float64)
    linear = affine[:3, :3]
    diagonal = np.diag(linear).copy()
    if np.any(linear != np.diag(diagonal)) or np.any(diagonal <= 0):
        raise ValueError(f"{path}: the affine must be axis-aligned with a positive diagonal "
                         f"(voxel axes along +x, +y, +z), got 3 x 3 part {linear.tolist()}")
    zooms = np.asarray(img.header.get_zooms()[:3], dtype=np.float64)
    if not np.allclose(zooms, diagonal, rtol=1e-6, atol=0.0):
        raise ValueError(f"{path}: the header's voxel sizes {zooms.tolist()} disagree with "
                         f"the affine's diagonal {diagonal.tolist()}")
    values = np.ascontiguousarray(img.get_fdata(dtype=np.dtype(dtype), caching="unchanged"))
    if not values.flags.owndata:   # never wrap memory nibabel may still hold
        values = values.copy()
    # The Field is cached and shared: its samples are seen through a read-only buffer,
    # which numpy refuses to make writable again (a read-only view of a writable
    # array, what volvis_ref._validate.read_only gives, could be).
    values = np.asarray(memoryview(values).toreadonly())
    return Field._wrap(values, spacing=zooms, origin=affine[:3, 3], name=name, level=level)
