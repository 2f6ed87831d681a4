"""Porosity functions of the Skorokhod-type porous plastic body, eq. (2) of docs/model.md.

    phi(theta) = (1 - theta)^(5/3)
    Psi(theta) = (2/3) (1 - theta + theta^2/2) / theta * phi(theta)

Both are compiled with numba so that the lumped kernel and the FE constitutive update call the
same definition; they accept scalars and numpy arrays alike.
"""
from base.compiled import njit


@njit(cache=True, error_model="numpy")
def phi(theta):
    """Shear porosity function phi(theta), eq. (2)."""
    return (1.0 - theta) ** (5.0 / 3.0)


@njit(cache=True, error_model="numpy")
def Psi(theta):
    """Bulk porosity function Psi(theta), eq. (2); diverges like 2/(3 theta) as theta -> 0."""
    return (2.0 / 3.0) * (1.0 - theta + 0.5 * theta * theta) / theta * phi(theta)
