"""Surface reconstruction from point clouds: normals, Poisson, point-set surfaces, Power Crust."""

from volvis_ref.reconstruct.normals import estimate_normals

__all__ = ["estimate_normals"]
from volvis_ref.reconstruct.eigen_crust import eigen_crust  # noqa: E402
from volvis_ref.reconstruct.mls import mls_implicit, mls_project, mls_surface  # noqa: E402
from volvis_ref.reconstruct.orient import orient_normals  # noqa: E402
from volvis_ref.reconstruct.poisson import poisson, poisson_indicator  # noqa: E402
from volvis_ref.reconstruct.power_crust import poles, power_crust  # noqa: E402

__all__ += ["orient_normals", "poisson", "poisson_indicator", "mls_implicit", "mls_project",
            "mls_surface", "poles", "power_crust", "eigen_crust"]
