"""The lumped model's uniform compaction of a scene as radial profiles (the dashed reference lines)."""
import functools

import numpy as np


class Reference:
    """The lumped model's uniform compaction of the same scene, as functions of time.

    ``R(t)`` is a cubic Hermite interpolant of the trajectory's interface radius and velocity (the
    solver's steps are few and long); porosity follows from (6). Beyond the lumped run's end the
    end state holds.
    """

    def __init__(self, scene, t, R, v=None, rho_end=None, ended_by=None):
        from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

        t, R = np.asarray(t, float), np.asarray(R, float)
        keep = np.r_[True, np.diff(t) > 0]  # events repeat a time
        t, R = t[keep], R[keep]
        self.scene, self.t = scene, t
        self.rho_end, self.ended_by = rho_end, ended_by
        if len(t) < 2:
            self._R = lambda x: np.full_like(np.asarray(x, float), R[-1])
            self._V = lambda x: np.zeros_like(np.asarray(x, float))
        elif v is not None:
            spline = CubicHermiteSpline(t, R, np.asarray(v, float)[keep])
            self._R, self._V = spline, spline.derivative()
        else:
            spline = PchipInterpolator(t, R)
            self._R, self._V = spline, spline.derivative()

    @functools.cached_property
    def path(self):
        """The scene's uniform path (eq. (5)), built once for all the times drawn."""
        from lumped.uniform import UniformPath

        g, pw = self.scene.geometry, self.scene.powder
        return UniformPath(g.rod_radius, g.powder_radius, pw.theta0, pw.hardening)

    def _clamp(self, t):
        return min(max(t, self.t[0]), self.t[-1])

    def R_at(self, t):
        return float(self._R(self._clamp(t)))

    def V_at(self, t):
        return 0.0 if not self.t[0] <= t <= self.t[-1] else float(self._V(t))

    def theta_at(self, t):
        from lumped.uniform import theta_of_R

        g, pw = self.scene.geometry, self.scene.powder
        return max(0.0, float(theta_of_R(self.R_at(t), g.rod_radius, g.powder_radius, pw.theta0)))

    def profile(self, name, t):
        """``(r, value_SI)`` of the uniform-compaction reference for field ``name`` at ``t``, or None.

        The rigid-plastic lumped density is an unloaded density: it is the reference of both
        ``rho_unloaded`` and (as the FE's elastic strain is small) ``rho``.
        """
        g, pw = self.scene.geometry, self.scene.powder
        theta = self.theta_at(t)
        R = self.R_at(t)
        r_in = g.rod_radius
        if name == "theta":
            return np.array([r_in, R]), np.array([theta, theta])
        if name in ("rho", "rho_unloaded"):
            rho = pw.rho_max * (1.0 - theta)
            return np.array([r_in, R]), np.array([rho, rho])
        if name == "Gamma0":
            G = float(self.path.Gamma0(theta))
            return np.array([r_in, R]), np.array([G, G])
        if name in ("u", "v"):
            from lumped.uniform import R_c_of_R, powder_point_radius, uniform_velocity

            # material points of the uniformly compacted powder and of the incompressible shell (6)
            r0 = np.linspace(r_in, g.powder_radius, 60)
            r = powder_point_radius(r0, R, r_in, g.powder_radius)
            if g.has_shell:
                r0s = np.linspace(g.powder_radius, g.shell_radius, 20)[1:]
                r0 = np.r_[r0, r0s]
                r = np.r_[r, R_c_of_R(R, g.powder_radius, r0s)]
            if name == "u":
                return r, r - r0
            return r, uniform_velocity(r, R, self.V_at(t), r_in)
        return None


def lumped_reference(scene):
    """The lumped model's trajectory for ``scene`` as a :class:`Reference`, or ``(None, why)``."""
    from lumped.solver import solve

    try:
        res = solve(scene)
    except Exception as err:  # a reference is optional: say why it is missing, draw the rest
        return None, f"lumped model failed: {type(err).__name__}: {err}"
    return Reference(scene, res.t, res.R, res.v, res.rho_end, res.ended_by), None
