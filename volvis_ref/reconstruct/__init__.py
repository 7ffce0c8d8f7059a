"""Surface reconstruction from point clouds: normals, Poisson, point-set surfaces, Power Crust."""

from volvis_ref.reconstruct.normals import estimate_normals

__all__ = ["estimate_normals"]
