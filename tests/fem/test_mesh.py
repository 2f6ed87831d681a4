"""FE mesh, mass and forms (docs/fem.md "Kinematics"): the hand-vectorised kernels against scikit-fem."""
import numpy as np
import pytest

from fem.elements import Law, Points, tangent_force, update_elements
from fem.mesh import (
    assemble_internal_force,
    assemble_lumped_mass,
    element_masses,
    graded,
    internal_force_kernel,
    lumped_mass,
    radial_nodes,
)
from fem.model import build_model, tube_model
from fem.settings import load_scene


@pytest.mark.parametrize("r_m", [0.0, 1e-3])
def test_internal_force_kernel_matches_skfem_assembly(r_m):
    """The explicit kernel is the same linear form as skfem's assembly, on a graded mesh with and
    without the axis, for arbitrary element stresses."""
    r, _ = radial_nodes(r_m, 10e-3, 14e-3, 37, 11, shell_grading=3.0)
    rng = np.random.default_rng(1)
    x = r * (1.0 - 0.2 * rng.random(r.size) * (r > 0))  # a current configuration
    x = np.sort(x)
    sr, st = rng.normal(size=(2, x.size - 1)) * 1e8
    f = np.empty_like(x)
    internal_force_kernel(x, sr, st, f)
    ref = assemble_internal_force(x, sr, st)
    assert np.max(np.abs(f - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_graded_shell():
    r = graded(1.0, 2.0, 10, 4.0)
    h = np.diff(r)
    assert r[0] == 1.0 and abs(r[-1] - 2.0) < 1e-15
    assert h[-1] / h[0] == pytest.approx(4.0)
    assert np.all(np.diff(h) > 0)


def test_mass_exact():
    """Lumped nodal mass (skfem assembly, row sums) sums to the exact mass
    ``sum rho0 pi (r_b^2 - r_a^2)`` (per unit length), to round-off."""
    scene = load_scene("scenes/default.toml")
    m = build_model(scene)
    exact = scene.powder.rho0 * np.pi * (10e-3 ** 2 - 1e-3 ** 2) + 8960.0 * np.pi * (11e-3 ** 2 - 10e-3 ** 2)
    assert m.mass_node.sum() == pytest.approx(exact, rel=1e-13)
    assert m.mass_e.sum() == pytest.approx(exact, rel=1e-13)
    assert np.all(m.mass_node > 0)
    # each node carries int rho0 N_i 2 pi r dr: check one node by hand
    r = m.r0
    m2 = lumped_mass(r[:3], np.full(2, 2.0))
    a, b, c = r[:3]
    exact_mid = 2 * np.pi * 2.0 * ((b ** 3 - a ** 3) / 3 - a * (b ** 2 - a ** 2) / 2) / (b - a) \
        + 2 * np.pi * 2.0 * (c * (c ** 2 - b ** 2) / 2 - (c ** 3 - b ** 3) / 3) / (c - b)
    assert m2[1] == pytest.approx(exact_mid, rel=1e-13)
    # powder and shell are two bodies with their own interface nodes (at the same initial radius)
    assert m.split == 200 and r[200] == r[201] == 10e-3
    assert element_masses(np.delete(r, m.split + 1), m.rho0).sum() == pytest.approx(exact, rel=1e-13)


def test_lumped_mass_is_the_assembly():
    """The closed-form lumped mass is scikit-fem's assembled row sums of the consistent mass, to
    round-off, on graded meshes with a density per element (a wrong vertex weight, 2a + b swapped
    for a + 2b, is off by a part in ten here)."""
    rng = np.random.default_rng(7)
    for n in (1, 3, 40):
        r = 1e-3 + np.cumsum(rng.uniform(0.1e-3, 1e-3, n + 1))
        rho = rng.uniform(1000.0, 9000.0, n)
        ref = assemble_lumped_mass(r, rho)
        assert np.allclose(lumped_mass(r, rho), ref, rtol=1e-13, atol=0.0)
    # a rod-less mesh from the axis: the node at r = 0 carries a third of the first element's mass
    m = lumped_mass(np.array([0.0, 1.0]), np.array([3.0 / np.pi]))
    assert m == pytest.approx([1.0, 2.0], rel=1e-15)


@pytest.mark.parametrize("which", ["powder", "copper"])
def test_tangent_force_is_derivative_of_internal_force(which):
    """The consistent tangent of the implicit integrator is the derivative of the internal force
    (return mapping included), checked by central differences."""
    if which == "powder":
        scene = load_scene("scenes/default.toml", {"fem.elements_powder": 6, "fem.elements_shell": 2})
        m = build_model(scene)
        x0 = m.r0.copy()
        x1 = x0 - 1e-4 * (x0 - x0[0]) / (x0[-1] - x0[0])  # compaction, yielding everywhere
    else:
        m = tube_model(5e-3, 10e-3, 6, 1e7, 1e-3)
        x0 = m.r0.copy()
        x1 = x0 - 8e-8 / x0 - 1e-6 * x0 / x0[-1]  # mostly shear, beyond yield
    n, N = m.n_elements, m.r0.size
    sig0 = np.zeros((n, 3))
    sig0[:, :] = -1e7 if which == "copper" else 0.0
    th0 = m.theta0.astype(float)
    G0 = np.full(n, 0.05) * (m.region == 0)
    ep0 = np.zeros(n)

    def force(x, tangent=True):
        new = Points(np.empty((n, 3)), np.empty(n), np.empty(n), np.empty(n))
        dpl = np.empty(n)
        deps, depsp = np.empty((n, 3)), np.empty((n, 3))
        D = np.empty((n, 3, 3))
        assert update_elements(x0, x - x0, m.body(), Law(*m.hardening), Points(sig0, th0, G0, ep0), new, True,
                               dpl, deps, depsp, D) == -1
        K = [np.empty(N) for _ in range(3)]
        fi = np.empty(N)
        tangent_force(x0, x - x0, m.split, new.sig, D, *K, fi)
        return fi, K, dpl

    f, (lo, di, up), dpl = force(x1)
    assert np.all(dpl > 0)  # all points plastic: the plastic tangent is what is tested
    Kfull = np.diag(di) + np.diag(lo[:-1], -1) + np.diag(up[:-1], 1)
    eps = 1e-9 * x0[-1]
    Kfd = np.empty_like(Kfull)
    for j in range(N):
        xp, xm = x1.copy(), x1.copy()
        xp[j] += eps
        xm[j] -= eps
        Kfd[:, j] = (force(xp)[0] - force(xm)[0]) / (2 * eps)
    assert np.max(np.abs(Kfull - Kfd)) <= 2e-5 * np.max(np.abs(Kfd))


@pytest.mark.parametrize("over", [{}, {"geometry.shell_radius": 0.3}, {"geometry.shell_radius": 1.0},
                                  {"pulse.period": 0.5e-6}, {"geometry.rod_radius": 9.99e-3}])
def test_automatic_mesh_no_region_dictates_the_step(over):
    """Automatic mesh (fem.mesh.scene_nodes): the shell's smallest element transit time is not
    below the powder's (so the stable step is the powder's, as on the default scene), the innermost
    shell element matches the powder element's within the 10 % growth, sizes grow by at most 10 %
    per element, the largest is at most 1/40 of the wavelength c T (and ~L_s / 20), the mesh ends
    exactly at R_c0."""
    from fem.elements import stable_step

    sc = load_scene("scenes/default.toml", over)
    m = build_model(sc)
    g = sc.geometry
    tau = m.element_transit_times()
    pw = m.region == 0
    assert m.r0[-1] == pytest.approx(g.shell_radius, rel=1e-14) and m.r0[0] == g.rod_radius
    assert tau[~pw].min() >= tau[pw].min() * (1 - 1e-12)
    assert tau[~pw][0] <= 1.1 * tau[pw][-1]
    h = (m.r0[m.left + 1] - m.r0[m.left])[~pw]
    assert np.all(h[1:] / h[:-1] <= 1.1 * (1 + 1e-9))
    c_s = 1.0 / tau[~pw][0] * h[0]
    assert h.max() <= 1.1 * min((g.shell_radius - g.powder_radius) / 20, c_s * sc.pulse.period / 40)
    if "geometry.rod_radius" not in over:  # same powder mesh as the default scene: same stable step
        d = build_model(load_scene("scenes/default.toml"))
        dt = stable_step(m.r0, m.body(), m.theta0, np.zeros(m.n_elements), 0.06, 1.2)[0]
        dt0 = stable_step(d.r0, d.body(), d.theta0, np.zeros(d.n_elements), 0.06, 1.2)[0]
        assert dt == pytest.approx(dt0, rel=1e-3)


def test_automatic_powder_count():
    """200 powder elements across a thick layer (the default scene), 4 across a 10 um layer (not 200
    of 50 nm: a 5 ps step), R0/400 elements in between; fem.refinement multiplies the count and
    divides the shell's sizes."""
    def elements_powder(over):
        return int(build_model(load_scene("scenes/default.toml", over)).powder.sum())

    assert elements_powder({}) == 200
    assert elements_powder({"geometry.rod_radius": 9.99e-3}) == 4
    assert elements_powder({"geometry.rod_radius": 9e-3}) == 40  # 1 mm / (10 mm / 400)
    assert elements_powder({"geometry.rod_radius": 9e-3, "fem.refinement": 2}) == 80
    m1 = build_model(load_scene("scenes/default.toml", {"geometry.shell_radius": 0.3}))
    m2 = build_model(load_scene("scenes/default.toml", {"geometry.shell_radius": 0.3, "fem.refinement": 2}))
    h1, h2 = (m.r0[m.left + 1] - m.r0[m.left] for m in (m1, m2))
    assert h2.max() == pytest.approx(h1.max() / 2, rel=0.1)
    assert h2.min() == pytest.approx(h1.min() / 2, rel=0.1)
