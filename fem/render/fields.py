"""The fields a result holds and how people see them (label, human unit, colour map)."""
from dataclasses import dataclass

from base.errors import InputError


class RenderError(InputError):
    """Bad input to the renderer; the message says what and what is allowed (exit code 2)."""


@dataclass(frozen=True)
class Field:
    label: str  # for people
    unit: str  # human unit
    scale: float  # SI value * scale = value in the human unit
    center: str  # "cell" | "point"
    shell: bool  # meaningful in the shell too (drawn in the profiles there)
    cmap: str = "viridis"
    clim: tuple | None = None  # fixed colour range (human units), else the data's


FIELDS = {
    "theta": Field("porosity", "%", 100.0, "cell", False),
    "rho": Field("density under load", "g/cm^3", 1e-3, "cell", False),
    "rho_unloaded": Field("unloaded density", "g/cm^3", 1e-3, "cell", False),
    "sigma_r": Field("radial stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "sigma_theta": Field("hoop stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "sigma_z": Field("axial stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "Gamma0": Field("hardening measure Gamma0", "-", 1.0, "cell", False),
    "plastic": Field("yielding (1) / elastic (0)", "-", 1.0, "cell", True, clim=(0.0, 1.0)),
    "u": Field("radial displacement", "mm", 1e3, "point", True, "coolwarm"),
    "v": Field("radial velocity", "m/s", 1.0, "point", True, "coolwarm"),
}


def bar_title(field):
    """``label [unit]`` (no unit for dimensionless fields)."""
    return f"{field.label} [{field.unit}]" if field.unit != "-" else field.label
