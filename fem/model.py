"""The discrete model of one scene: mesh, materials and loads as flat arrays (SI units).

:func:`build_model` turns a :class:`lumped.scene.Scene` into a :class:`Model` (docs/fem.md: rod or
axis, powder, optional copper shell, ``p_c(t)`` of the scene on the current outer surface). The
rod is a unilateral contact, the axis a symmetry (``u = 0``); powder and shell are two bodies with
their own interface nodes (:mod:`fem.contact`).
:func:`tube_model` builds a copper-only tube for the verification tests (Lame, wave arrival,
elastic-perfectly-plastic cylinder); it is not reachable from a scene.

FE-only assumptions (docs/fem.md), documented here once:

- elasticity: powder ``E(theta) = E_s phi(theta)``, ``nu_s`` (scene ``powder.E_s``, ``powder.nu_s``;
  alpha-AM 380 GPa, AM 260 GPa, 0.23); copper ``E = 125 GPa``, ``nu = 0.34``; both times
  ``fem.elastic_scale`` (large values approach the rigid-plastic limit of the lumped model);
- artificial bulk viscosity (explicit integrator only), ``fem.viscosity_linear`` and
  ``fem.viscosity_quadratic``; its dissipation is booked in the energy balance.
"""
from dataclasses import dataclass, field

import numpy as np

from lumped import copper
from lumped import pulse as pulses
from lumped.pulse import STEP, Load

from .contact import AXIS, FREE, ROD
from .materials import compile_hardening
from .mesh import POWDER, SHELL, element_masses, lumped_mass, scene_counts, scene_nodes


@dataclass
class Model:
    """A scene as arrays. Nodes: ``r0`` (initial radii); the powder/shell interface has two nodes
    when the bodies are in unilateral contact (``split < n``, :mod:`fem.elements`), else one."""

    r0: np.ndarray  # initial nodal radii, m
    region: np.ndarray  # per element: mesh.POWDER or mesh.SHELL
    Eb: np.ndarray  # per element: E_s * scale (powder) or E * scale (copper), Pa
    nu: np.ndarray  # per element Poisson ratio
    rho0: np.ndarray  # per element initial density, kg/m^3
    theta0: np.ndarray  # per element initial porosity (0 in the shell)
    inner: int  # the inner boundary: contact.FREE, AXIS or ROD
    hardening: tuple  # compiled powder hardening (x, c, Gamma_hi)
    pulse: Load  # p_c(t) on the outer surface (lumped.pulse.p_c)
    rho_max: float = 1.0
    copper_hardening: bool = True  # False only for the elastic-perfectly-plastic test
    split: int = -1  # first element of the second body (own interface node); -1: none
    r_rod: float = 0.0  # rod radius (contact.ROD), m
    mass_e: np.ndarray = field(init=False)
    mass_node: np.ndarray = field(init=False)

    def __post_init__(self):
        n = self.region.size
        if self.split < 0:
            self.split = n
        if self.r0.size != n + 1 + (self.split < n):
            raise ValueError("fem.model.Model: node count does not match the elements and the split")
        self.left = np.arange(n) + (np.arange(n) >= self.split)
        if self.split < n:  # each body its own masses
            p = self.split
            r_in, r_out = self.r0[:p + 1], self.r0[p + 1:]
            self.mass_e = np.r_[element_masses(r_in, self.rho0[:p]), element_masses(r_out, self.rho0[p:])]
            self.mass_node = np.r_[lumped_mass(r_in, self.rho0[:p]), lumped_mass(r_out, self.rho0[p:])]
        else:
            self.mass_e = element_masses(self.r0, self.rho0)
            self.mass_node = lumped_mass(self.r0, self.rho0)
        #: per element: in the powder; the powder elements' masses (the regions are fixed)
        self.powder = self.region == POWDER
        self.powder_mass = self.mass_e[self.powder]

    @property
    def n_elements(self):
        return self.region.size

    @property
    def n_powder_nodes(self):
        """Index of the powder's outer node (``R``)."""
        return int(np.count_nonzero(self.powder))

    def volumes(self, x):
        """Element volumes per unit length at nodal radii ``x``."""
        return np.pi * (x[self.left + 1] ** 2 - x[self.left] ** 2)

    def body(self):
        """The :data:`fem.elements.Body` bundle of the compiled steps."""
        from .elements import Body

        return Body(self.mass_node, self.mass_e, self.region, self.Eb, self.nu, int(self.split),
                    int(self.inner), float(self.r_rod), bool(self.copper_hardening))

    def element_transit_times(self):
        """Elastic wave transit time ``h_e / c_e`` of each element in the initial state, s."""
        from .elements import wave_speed

        h = self.r0[self.left + 1] - self.r0[self.left]
        c = np.array([wave_speed(int(g), E, n, th, rho) for g, E, n, th, rho in
                      zip(self.region, self.Eb, self.nu, self.theta0, self.rho0, strict=True)])
        return h / c

    def transit_time(self):
        """Elastic wave transit time through all elements in the initial state, s."""
        return float(np.sum(self.element_transit_times()))


def _speeds(scene):
    """``(c_shell / c_powder, c_shell T)`` for the automatic mesh (:func:`fem.mesh.scene_nodes`):
    the powder's longitudinal speed in its initial state, the shell's elastic wavelength over the pulse's time
    scale (infinite under a step pulse)."""
    from .elements import wave_speed

    pw, s = scene.powder, scene.fem.elastic_scale
    c_p = wave_speed(POWDER, pw.E_s * s, pw.nu_s, pw.theta0, pw.rho0)
    c_s = wave_speed(SHELL, copper.E * s, copper.nu, 0.0, copper.rho_c)
    T = float("inf") if scene.pulse.shape_code == STEP else scene.pulse.period
    return c_s / c_p, c_s * T


def element_counts(scene):
    """``(powder, shell)`` element counts of the scene's mesh (:func:`fem.mesh.scene_counts`),
    without building it."""
    g, fs = scene.geometry, scene.fem
    return scene_counts(g.rod_radius, g.powder_radius, g.shell_radius, *_speeds(scene),
                        elements_powder=fs.elements_powder, elements_shell=fs.elements_shell,
                        refinement=fs.refinement)


def build_model(scene, copper_hardening=True):
    """The model of a scene (docs/fem.md). ``copper_hardening=False`` is for tests only."""
    g, pw, pu, fs = scene.geometry, scene.powder, scene.pulse, scene.fem
    r0, region = scene_nodes(g.rod_radius, g.powder_radius, g.shell_radius, *_speeds(scene),
                             elements_powder=fs.elements_powder, elements_shell=fs.elements_shell,
                             shell_grading=fs.shell_grading, refinement=fs.refinement)
    powder = region == POWDER
    split = -1
    if g.has_shell:  # powder and shell: two bodies, each its own interface node (docs/fem.md)
        split = int(np.count_nonzero(powder))
        r0 = np.insert(r0, split + 1, r0[split])
    s = fs.elastic_scale
    Eb = np.where(powder, pw.E_s * s, copper.E * s)
    nu = np.where(powder, pw.nu_s, copper.nu)
    rho0 = np.where(powder, pw.rho0, copper.rho_c)
    theta0 = np.where(powder, pw.theta0, 0.0)
    return Model(r0, region, Eb, nu, rho0, theta0, ROD if g.has_rod else AXIS,
                 compile_hardening(pw.hardening), pu.load(), pw.rho_max, copper_hardening, split,
                 g.rod_radius)


def tube_model(a, b, n, p_m, T, shape="sin2", cycles=np.inf, fixed_inner=False, copper_hardening=True,
               nu=None, E=None, hardening=None):
    """A copper tube ``a < r < b`` (``n`` elements) loaded by ``p_c`` outside: verification only.

    ``nu``/``E`` override copper's elastic data (e.g. a near-incompressible tube for the classical
    plane-strain plastic solution); ``hardening`` is any powder law (unused, no powder)."""
    from lumped.hardening import SaturatingHardening

    r0 = np.linspace(a, b, n + 1)
    region = np.full(n, SHELL, dtype=np.int64)
    law = hardening or SaturatingHardening(1e9, 0.3, 0.87)
    load = pulses.step(p_m, T) if shape == "step" else pulses.sin2(p_m, T, cycles=cycles)
    return Model(r0, region, np.full(n, copper.E if E is None else E),
                 np.full(n, copper.nu if nu is None else nu), np.full(n, copper.rho_c), np.zeros(n),
                 AXIS if fixed_inner else FREE, compile_hardening(law), load, 1.0, copper_hardening)
