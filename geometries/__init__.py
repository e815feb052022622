"""gmsh builders of the surfaces used by demos, tests and users (one module per shape).

Every builder runs gmsh on rank 0 only and returns a distributed, checked
`fenics_active.meshes.Surface`, so it works unchanged under ``mpirun``.
"""

from geometries.closed import ellipsoid, sphere, torus
from geometries.flat import rectangle

__all__ = ["ellipsoid", "rectangle", "sphere", "torus"]
