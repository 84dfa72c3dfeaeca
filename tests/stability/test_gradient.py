"""Quality as a function of the contacts' surface coordinates: gradients and ascent."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ChartDomainError, DexkinError
from dexkin.stability import (
    SMOOTH_MEASURES,
    ContactFrictionModel,
    ContactSystem,
    ascend,
    force_closure,
    quality_gradient,
    quality_of_alpha,
    scaled_grasp_map_derivative,
)
from dexkin.surfaces import Ellipsoid, Sphere

SOFT = ContactFrictionModel("soft_finger", 0.5, 0.05)
HARD = ContactFrictionModel("point_with_friction", 0.5)
A3 = np.array([[0.2, 0.1], [-0.3, 2.0], [0.4, 4.0]])
SURFACES = [Sphere(1.3), Ellipsoid(1.0, 0.7, 0.5)]  # the ellipsoid's chart is not orthogonal


def central_difference(f, a: np.ndarray, h: float = 1e-6) -> np.ndarray:
    out = []
    for i in range(a.shape[-2]):
        for ll in range(2):
            e = np.zeros_like(a)
            e[..., i, ll] = h
            out.append((f(a + e) - f(a - e)) / (2 * h))
    return np.stack(out, axis=-1)


@pytest.mark.parametrize("surface", SURFACES, ids=repr)
@pytest.mark.parametrize("friction", [SOFT, HARD, ContactFrictionModel("frictionless")],
                         ids=lambda f: f.kind)
def test_grasp_map_derivative_against_finite_differences(surface, friction) -> None:
    """∂G_s/∂α from the Weingarten map and the torsion form vs central differences of G_s built
    from the chart alone."""
    psi = np.array([0.3, -1.0, 2.0])
    Gs, dG = scaled_grasp_map_derivative(surface, A3, friction, psi=psi)
    assert dG.shape == (3, 2) + Gs.shape

    def G_of(a):
        return ContactSystem.from_surface(surface, a, friction, psi=psi).scaled_grasp_map()

    fd = central_difference(G_of, A3)  # (6, N, 6)
    assert np.allclose(np.moveaxis(fd, -1, 0), dG.reshape((6,) + Gs.shape), atol=1e-8)


@pytest.mark.parametrize("surface", SURFACES, ids=repr)
@pytest.mark.parametrize("measure", SMOOTH_MEASURES)
def test_analytic_gradient_against_finite_differences(surface, measure: str) -> None:
    g = quality_gradient(surface, A3, SOFT, measure, method="analytic")
    fd = central_difference(lambda a: quality_of_alpha(surface, a, SOFT, measure), A3)
    assert g.shape == (3, 2)
    assert np.allclose(g.reshape(-1), fd, atol=1e-7 * max(1.0, np.abs(fd).max()))
    assert np.abs(g).max() > 1e-3  # not trivially zero
    # The library's own finite differences (the route for non-smooth measures) agree.
    g_fd = quality_gradient(surface, A3, SOFT, measure, method="finite_difference")
    assert np.allclose(g, g_fd, atol=1e-6)


def test_symmetric_grasp_is_a_critical_point() -> None:
    """Three contacts 120° apart on a sphere's equator: by symmetry (a 3-fold rotation and the
    reflection in the equator) every gradient vanishes — a reference value for the analytic
    gradient, valid although singular values repeat there."""
    a = np.array([[0.0, 0.0], [0.0, 2 * np.pi / 3], [0.0, 4 * np.pi / 3]])
    g = quality_gradient(Sphere(1.0), a, HARD, "ellipsoid_volume")
    assert np.allclose(g, 0, atol=1e-12)
    # Away from it the gradient is not zero.
    assert np.abs(quality_gradient(Sphere(1.0), A3, HARD, "ellipsoid_volume")).max() > 0.1


def test_nonsmooth_measures_use_finite_differences() -> None:
    g = quality_gradient(Sphere(1.0), A3, HARD, "epsilon_l1")
    step = 1e-4
    for i, ll in ((0, 0), (2, 1)):
        e = np.zeros_like(A3)
        e[i, ll] = step
        fd = (quality_of_alpha(Sphere(1.0), A3 + e, HARD, "epsilon_l1")
              - quality_of_alpha(Sphere(1.0), A3 - e, HARD, "epsilon_l1")) / (2 * step)
        assert g[i, ll] == pytest.approx(float(fd), abs=1e-4)
    with pytest.raises(DexkinError, match=r"'epsilon_l1' has no analytic gradient"):
        quality_gradient(Sphere(1.0), A3, HARD, "epsilon_l1", method="analytic")


def test_one_sided_differences_at_a_chart_bound() -> None:
    s = Sphere(1.0)
    a = A3.copy()
    a[0, 0] = np.pi / 2 - 5e-6  # within one FD step of the pole's margin
    g = quality_gradient(s, a, HARD, "sigma_min", method="finite_difference")
    assert np.all(np.isfinite(g))
    assert np.allclose(g, quality_gradient(s, a, HARD, "sigma_min"), atol=1e-4)
    with pytest.raises(ChartDomainError, match=r"outside the chart domain"):
        quality_gradient(s, np.array([[2.0, 0.0], [0, 1], [0, 2]]), HARD, "sigma_min")


def test_tangent_axes_do_not_matter() -> None:
    """Cones are symmetric about the normal: turning the tangent axes by ψ changes nothing exact;
    linearized-cone ε changes, by less as the number of edges grows."""
    s = Ellipsoid(1.0, 0.7, 0.5)
    psi = np.array([0.4, -1.3, 2.2])
    for measure in SMOOTH_MEASURES:
        assert quality_of_alpha(s, A3, SOFT, measure, psi=psi) == pytest.approx(
            float(quality_of_alpha(s, A3, SOFT, measure)), rel=1e-12)
        assert np.allclose(quality_gradient(s, A3, SOFT, measure, psi=psi),
                           quality_gradient(s, A3, SOFT, measure), atol=1e-12)
    m0 = force_closure(ContactSystem.from_surface(s, A3, SOFT), cone="exact").margin
    m1 = force_closure(ContactSystem.from_surface(s, A3, SOFT, psi=psi), cone="exact").margin
    assert float(m1) == pytest.approx(float(m0), abs=1e-9)
    diffs = [abs(float(quality_of_alpha(s, A3, HARD, "epsilon_l1", n_edges=n, psi=psi))
                 - float(quality_of_alpha(s, A3, HARD, "epsilon_l1", n_edges=n)))
             for n in (4, 32)]
    assert diffs[0] > 1e-3 and diffs[1] < diffs[0] / 10


def test_scaling_the_object_changes_no_quality() -> None:
    """Sphere(ρ) and Sphere(cρ) at the same α, with the default L = the surface's length scale:
    every measure and every gradient (α is dimensionless on a sphere) is the same."""
    for measure in ("sigma_min", "ellipsoid_volume", "epsilon_l1", "margin"):
        ref = quality_of_alpha(Sphere(1.0), A3, SOFT, measure)
        soft_big = ContactFrictionModel("soft_finger", 0.5, 0.05 * 40)
        big = quality_of_alpha(Sphere(40.0), A3, soft_big, measure)
        assert float(big) == pytest.approx(float(ref), rel=1e-9, abs=1e-12), measure
    assert np.allclose(quality_gradient(Sphere(40.0), A3, ContactFrictionModel(
        "soft_finger", 0.5, 2.0), "sigma_min"), quality_gradient(Sphere(1.0), A3, SOFT,
                                                                "sigma_min"), atol=1e-12)


def test_batched_gradients_equal_unbatched() -> None:
    batch = np.stack([A3, A3 + 0.1, A3 - 0.05])
    for method in ("analytic", "finite_difference"):
        g = quality_gradient(Sphere(1.0), batch, SOFT, "isotropy", method=method)
        assert g.shape == (3, 3, 2)
        for k in range(3):
            assert np.allclose(g[k], quality_gradient(Sphere(1.0), batch[k], SOFT, "isotropy",
                                                      method=method), atol=1e-12)
    assert quality_of_alpha(Sphere(1.0), batch, SOFT, "epsilon_l1").shape == (3,)


START = np.array([[0.3, 0.0], [-0.2, 1.2], [0.5, 2.2]])  # bunched on one side: not closure


@pytest.mark.parametrize(("surface", "measure", "steps"), [
    (Sphere(1.0), "epsilon_l1", 8), (Sphere(1.0), "sigma_min", 20),
    (Ellipsoid(1.2, 0.9, 0.6), "ellipsoid_volume", 20), (Ellipsoid(1.2, 0.9, 0.6), "epsilon_l1", 8),
], ids=lambda x: repr(x) if not isinstance(x, int) else str(x))
def test_ascent_increases_the_measure_monotonically(surface, measure: str, steps: int) -> None:
    path = ascend(surface, START, HARD, measure, steps=steps, step_size=0.2)
    v = path.values
    assert path.alphas.shape == (len(v), 3, 2) and len(v) >= min(steps, 5) + 1
    assert np.all(np.diff(v) > 0)
    assert not np.any(surface.domain.violation(path.alphas))
    for a, val in zip(path.alphas[::3], v[::3], strict=True):
        assert float(quality_of_alpha(surface, a, HARD, measure)) == pytest.approx(val)
    if measure == "epsilon_l1":
        # From no force closure (ε < 0) to force closure.
        assert v[0] < 0 < v[-1]
        assert force_closure(ContactSystem.from_surface(surface, path.alphas[-1], HARD)
                             ).force_closure
    else:
        assert v[-1] > 1.5 * v[0]


def test_ascent_stops_at_a_critical_point() -> None:
    a = np.array([[0.0, 0.0], [0.0, 2 * np.pi / 3], [0.0, 4 * np.pi / 3]])
    path = ascend(Sphere(1.0), a + 0.05, HARD, "ellipsoid_volume", steps=200, step_size=0.3)
    assert path.converged and "vanished" in path.message
    assert path.values[-1] == pytest.approx(13.5, rel=1e-6)  # the symmetric grasp's value
    ref = quality_of_alpha(Sphere(1.0), a, HARD, "ellipsoid_volume")
    assert path.values[-1] == pytest.approx(float(ref), rel=1e-6)


def test_bad_inputs() -> None:
    with pytest.raises(DexkinError, match=r"unknown quality measure 'grip' for contacts on a "
                       r"surface; expected one of \['epsilon_l1'"):
        quality_of_alpha(Sphere(1.0), A3, HARD, "grip")
    with pytest.raises(DexkinError, match=r"unknown quality measure 'hand_manipulability'"):
        quality_gradient(Sphere(1.0), A3, HARD, "hand_manipulability")
    with pytest.raises(DexkinError, match=r"method must be 'auto', 'analytic' or "
                       r"'finite_difference'; got 'symbolic'"):
        quality_gradient(Sphere(1.0), A3, HARD, "sigma_min", method="symbolic")
    with pytest.raises(DexkinError, match=r"alphas0 must have shape \(m, 2\) \(one grasp\); got "
                       r"\(2, 3, 2\)"):
        ascend(Sphere(1.0), np.stack([A3, A3]), HARD, "sigma_min")
    with pytest.raises(DexkinError, match=r"step_size must be a finite number > 0; got 0.0"):
        ascend(Sphere(1.0), A3, HARD, "sigma_min", step_size=0.0)
