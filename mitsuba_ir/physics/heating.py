"""The laser heats the skin: a thin shell's temperature T(x, t) under a Gaussian beam.

The missile skin is a shell of thickness d [m] on the target's surface, unwrapped onto a grid: the cylinder's
circumference (periodic, arc length x = R phi [m], phi = 0 facing the observer, -Y) by a stretch of its axis
(z [m], the spot centre at z = 0), or a flat plate (``ShellGrid.plate``: the closed-form checks). Per unit area::

    rho c d dT/dt = k d lap(T) + alpha I(x, t) - n_rad eps sigma (T^4 - T_env^4) - n_conv h (T - T_air)

(W m^-2): conduction in the shell's plane, the absorbed laser irradiance, grey radiation from ``n_rad`` faces (1:
the outer skin; the interior is not cold space) and convection from ``n_conv`` faces. Finite volumes (conservative:
with the insulated edges no heat leaves but through the faces), theta time stepping (1: backward Euler; 0.5:
Crank-Nicolson), the T^4 term implicit: chord iterations with the factorised constant part of the Jacobian, then,
if they have not converged in 8 (very long steps), Newton with conjugate gradients preconditioned by it. Stable
for any step (the Jacobian is symmetric positive definite: capacity/dt + conduction + the losses' derivatives).

The beam: power P [W], 1/e^2 radius w [m] (``I = 2P/(pi w^2) exp(-2 rho^2/w^2)`` on a plane normal to it, rho the
distance from its axis), along the unit vector ``direction`` (default: from the observer, the laser riding with the
camera), aimed at the spot centre plus a pointing offset, with optional Gaussian jitter per step. A surface element
inclined by theta to the beam receives I cos(theta); the back of the cylinder none. Absorptivity alpha: given, or
Kirchhoff's from the surface's Sandford-Robertson parameters, alpha(theta) = eps g(b, theta)/G(b) (eq. A.1) -- the
MWIR values of appendix A, in want of the skin's reflectance at the laser's wavelength.

Units: SI throughout (m, s, K, W, kg, J); temperatures in kelvin.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import constants, integrate, sparse
from scipy.sparse import linalg as splinalg
from scipy.special import exp1

from mitsuba_ir.physics import mesh_uv as UV
from mitsuba_ir.physics import sandford_robertson as sr

SIGMA = constants.Stefan_Boltzmann  # W m^-2 K^-4


@dataclass(frozen=True)
class SkinMaterial:
    """Thermal properties at room temperature: k [W m^-1 K^-1], rho [kg m^-3], c [J kg^-1 K^-1], and the source."""

    name: str
    conductivity_w_m_k: float
    density_kg_m3: float
    heat_capacity_j_kg_k: float
    citation: str
    solidus_k: float = math.inf  # where the alloy starts to melt [K] (the model has no phase change above it)

    @property
    def diffusivity_m2_s(self) -> float:
        """kappa = k / (rho c) [m^2 s^-1]."""
        return self.conductivity_w_m_k / (self.density_kg_m3 * self.heat_capacity_j_kg_k)


_ASM = "ASM Aerospace Specification Metals Inc. data sheet (via MatWeb), room temperature"
#: named skin materials (room-temperature values; the model keeps them constant)
MATERIALS = {m.name: m for m in (
    SkinMaterial("al2024-t3", 121.0, 2780.0, 875.0, f"Aluminum 2024-T3: {_ASM}; solidus 502 C (melting range "
                 "502-638 C)", solidus_k=775.15),
    SkinMaterial("al7075-t6", 130.0, 2810.0, 960.0, f"Aluminum 7075-T6: {_ASM}; solidus 477 C (melting range "
                 "477-635 C)", solidus_k=750.15),
    SkinMaterial("steel-4130", 42.7, 7850.0, 477.0, "AISI 4130 steel, normalized: MatWeb data sheet, room temperature; "
                 "solidus 1432 C", solidus_k=1705.15),
    SkinMaterial("ti-6al-4v", 6.7, 4430.0, 526.3, f"Titanium Ti-6Al-4V (Grade 5), annealed: {_ASM}; solidus 1604 C "
                 "(melting range 1604-1660 C)", solidus_k=1877.15),
)}

#: the most time steps one run may take (a step count above it is refused before any work: ``dt_s`` too small)
MAX_STEPS = 200_000

#: the coarsest grid that resolves the beam: cell <= beam 1/e^2 radius x this
MAX_CELL_PER_RADIUS = 0.5


class MeltingWarning(UserWarning):
    """The skin's computed temperature passed its alloy's solidus: above it the model (constant room-temperature
    properties, no latent heat, no melt flow) is not physical."""


def _positive(**values) -> None:
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")


@dataclass(frozen=True)
class ShellGrid:
    """Cell centres of the unwrapped shell: ``nx`` cells of ``dx`` [m] across (periodic around a cylinder of
    ``radius_m``; a plate when ``radius_m`` is None), ``ny`` cells of ``dy`` [m] along, centred on the spot."""

    nx: int
    ny: int
    dx: float
    dy: float
    radius_m: float | None = None

    @classmethod
    def cylinder(cls, radius_m: float, length_m: float, spacing_m: float) -> ShellGrid:
        """The whole circumference (rounded to whole cells) by ``length_m`` of axis about the spot.

        Parameters
        ----------
        radius_m : float
            The cylinder's radius [m].
        length_m : float
            The stretch of axis modelled [m].
        spacing_m : float
            The cells' side [m] (rounded to whole cells around).

        Returns
        -------
        ShellGrid
        """
        _positive(radius_m=radius_m, length_m=length_m, spacing_m=spacing_m)
        nx = max(8, int(round(2 * math.pi * radius_m / spacing_m)))
        ny = max(3, int(round(length_m / spacing_m)))
        return cls(nx, ny, 2 * math.pi * radius_m / nx, length_m / ny, radius_m)

    @classmethod
    def plate(cls, size_m: float, spacing_m: float) -> ShellGrid:
        """A square plate of side ``size_m`` about the spot (insulated edges).

        Parameters
        ----------
        size_m : float
            The plate's side [m].
        spacing_m : float
            The cells' side [m].

        Returns
        -------
        ShellGrid
        """
        _positive(size_m=size_m, spacing_m=spacing_m)
        n = max(3, int(round(size_m / spacing_m)))
        return cls(n, n, size_m / n, size_m / n, None)

    @property
    def periodic(self) -> bool:
        return self.radius_m is not None

    @property
    def x_m(self) -> np.ndarray:
        """Cell centres across [m] (arc length from the line facing the observer), centred on 0."""
        return (np.arange(self.nx) - (self.nx - 1) / 2) * self.dx

    @property
    def y_m(self) -> np.ndarray:
        """Cell centres along [m], centred on 0 (the spot centre's height)."""
        return (np.arange(self.ny) - (self.ny - 1) / 2) * self.dy

    @property
    def cell_area_m2(self) -> float:
        return self.dx * self.dy

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(points (ny, nx, 3) [m], outward normals (ny, nx, 3)) in the scene's frame (target axis +Z, observer
        towards -Y): the plate lies in the x-z plane facing -Y.

        Returns
        -------
        points : ndarray, shape (ny, nx, 3)
            The cells' centres [m].
        normals : ndarray, shape (ny, nx, 3)
            Their outward unit normals [1].
        """
        X, Y = np.meshgrid(self.x_m, self.y_m)
        if not self.periodic:
            p = np.stack([X, np.zeros_like(X), Y], -1)
            n = np.broadcast_to(np.array([0.0, -1.0, 0.0]), p.shape)
            return p, np.array(n)
        phi = X / self.radius_m
        n = np.stack([np.sin(phi), -np.cos(phi), np.zeros_like(phi)], -1)
        p = np.stack([self.radius_m * np.sin(phi), -self.radius_m * np.cos(phi), Y], -1)
        return p, n

    def laplacian(self, k_d: float) -> sparse.csr_matrix:
        """Conduction operator L [W K^-1] (finite volumes, k d per edge): (L T)_i is the heat flowing into cell i;
        its columns sum to 0 (insulated edges across unless periodic, insulated ends along).

        Parameters
        ----------
        k_d : float
            Conductivity x thickness [W K-1].

        Returns
        -------
        scipy.sparse.csr_matrix
            The conduction operator [W K-1].
        """
        nx, ny = self.nx, self.ny
        idx = np.arange(nx * ny).reshape(ny, nx)
        gx, gy = k_d * self.dy / self.dx, k_d * self.dx / self.dy
        rows, cols, vals = [], [], []
        a, b = (idx, np.roll(idx, -1, axis=1)) if self.periodic else (idx[:, :-1], idx[:, 1:])
        pairs = [(a.ravel(), b.ravel(), gx), (idx[:-1].ravel(), idx[1:].ravel(), gy)]
        if self.periodic and nx == 1:
            pairs = pairs[1:]
        for i, j, g in pairs:
            rows += [i, j, i, j]
            cols += [j, i, i, j]
            vals += [np.full(len(i), g), np.full(len(i), g), np.full(len(i), -g), np.full(len(i), -g)]
        return sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                 shape=(nx * ny, nx * ny))


@dataclass(frozen=True)
class Beam:
    """The laser: ``power_w`` [W], 1/e^2 radius ``radius_m`` [m] at the target, propagation ``direction`` (unit, the
    scene's frame), aimed at the spot centre + ``offset_m`` (3-vector [m]), ``jitter_m`` rms pointing jitter per axis
    across the beam [m] (one draw per step, seeded), on from ``on_s`` to ``off_s`` [s]; ``sweep``: a direction that
    changes with time (a moving engagement), ``(times [s], directions)``, interpolated linearly and normalised between
    its samples and held beyond them (:meth:`at`), instead of ``direction``."""

    power_w: float
    radius_m: float
    direction: tuple = (0.0, 1.0, 0.0)
    offset_m: tuple = (0.0, 0.0, 0.0)
    jitter_m: float = 0.0
    on_s: float = 0.0
    off_s: float = math.inf
    sweep: tuple | None = None

    def at(self, t: float) -> Beam:
        """This beam at time ``t`` [s]: its swept direction then (itself without a sweep).

        Parameters
        ----------
        t : float
            [s].

        Returns
        -------
        Beam
        """
        if self.sweep is None:
            return self
        ts, ds = (np.asarray(x, float) for x in self.sweep)
        d = np.array([np.interp(t, ts, ds[:, i]) for i in range(3)])
        return dataclasses.replace(self, direction=tuple(d / np.linalg.norm(d)), sweep=None)

    def irradiance(self, points, normals, centre, shift=(0.0, 0.0, 0.0)) -> np.ndarray:
        """I cos(theta) [W m^-2] on surface elements at ``points`` (..., 3) with outward ``normals``; the beam axis
        through ``centre`` + offset + ``shift`` [m].

        Parameters
        ----------
        points : ndarray, shape (..., 3)
            Surface points [m].
        normals : ndarray, shape (..., 3)
            Their outward unit normals [1].
        centre : sequence of float
            The aim point [m].
        shift : sequence of float
            A pointing offset [m].

        Returns
        -------
        ndarray
            The incident irradiance I cos(theta) [W m-2].
        """
        b = np.asarray(self.direction, float)
        b = b / np.linalg.norm(b)
        d = points - (np.asarray(centre, float) + np.asarray(self.offset_m, float) + np.asarray(shift, float))
        along = d @ b
        rho2 = np.maximum(np.einsum("...i,...i->...", d, d) - along * along, 0.0)
        return (2 * self.power_w / (math.pi * self.radius_m ** 2) * np.exp(-2 * rho2 / self.radius_m ** 2) *
                self.cos_incidence(normals))

    def cos_incidence(self, normals) -> np.ndarray:
        """The cosine of the beam's incidence angle on surface elements with outward ``normals`` (0 facing away).

        Parameters
        ----------
        normals : ndarray, shape (..., 3)
            Outward unit normals [1].

        Returns
        -------
        ndarray
            cos(theta) [1], >= 0.
        """
        b = np.asarray(self.direction, float)
        return np.maximum(-(normals @ (b / np.linalg.norm(b))), 0.0)


@dataclass(frozen=True, kw_only=True)
class Skin:
    """The shell: ``material``, thickness ``thickness_m`` [m], thermal emissivity ``emissivity`` (grey, for the
    radiative loss), radiating faces ``radiating_faces`` (0, 1, 2), convection ``h_w_m2_k`` [W m^-2 K^-1] from
    ``convecting_faces``, surroundings ``environment_k`` (radiation) and ``air_k`` (convection) [K]."""

    material: SkinMaterial = MATERIALS["al2024-t3"]
    thickness_m: float = 2e-3
    emissivity: float  # no default: the set-up's (mitsuba_ir.config.heating.HeatSpec: the scene's)
    radiating_faces: int = 1
    h_w_m2_k: float = 0.0
    convecting_faces: int = 1
    environment_k: float = 300.0
    air_k: float = 300.0

    def validate(self) -> None:
        """Raise ValueError naming the first parameter out of its physical range (thickness, emissivity, losses)."""
        m = self.material
        checks = [("thickness_m", self.thickness_m > 0), ("emissivity", 0 <= self.emissivity <= 1),
                  ("conductivity_w_m_k", m.conductivity_w_m_k > 0), ("density_kg_m3", m.density_kg_m3 > 0),
                  ("heat_capacity_j_kg_k", m.heat_capacity_j_kg_k > 0), ("h_w_m2_k", self.h_w_m2_k >= 0),
                  ("environment_k", self.environment_k >= 0), ("air_k", self.air_k >= 0),
                  ("radiating_faces", self.radiating_faces in (0, 1, 2)),
                  ("convecting_faces", self.convecting_faces in (0, 1, 2))]
        for name, ok in checks:
            v = getattr(m, name, getattr(self, name, None))
            if not ok or (isinstance(v, float) and not math.isfinite(v)):
                raise ValueError(f"skin {name} = {v!r} is out of range")


@dataclass
class HeatResult:
    """Temperatures ``T`` (n_times, ny, nx) [K] at ``times_s`` (n_times,) [s] on ``grid``, the peak per time, and the
    energy ledger of every step [J]: absorbed, stored, lost (radiated + convected) and conducted out of the domain."""

    grid: ShellGrid
    times_s: np.ndarray
    T: np.ndarray
    ledger: dict = field(default_factory=dict)
    absorptivity: np.ndarray | None = None  # (ny, nx) alpha of each cell

    solidus_k: float = math.inf  # the material's solidus [K]

    @property
    def peak_temperature_k(self) -> np.ndarray:
        return self.T.reshape(len(self.times_s), -1).max(axis=1)

    @property
    def above_solidus(self) -> np.ndarray:
        """Per saved time: whether any cell is above the material's solidus (the model is not valid there)."""
        return self.peak_temperature_k > self.solidus_k

    def energy_residual(self) -> np.ndarray:
        """Per step: (absorbed - stored - lost - conducted out) / the largest of those four terms in the step
        (dimensionless; 0 for a step in which nothing moves; NaN where a term is not finite, never 0).

        Returns
        -------
        ndarray
            The relative residual per step [1].
        """
        L = self.ledger
        terms = [np.abs(L[k]) for k in ("absorbed_j", "stored_j", "lost_j", "conducted_out_j")]
        ref = np.maximum.reduce(terms)
        num = L["absorbed_j"] - L["stored_j"] - L["lost_j"] - L["conducted_out_j"]
        return np.divide(num, ref, out=np.zeros_like(num), where=ref != 0)  # (a NaN term: NaN, not 0)


def absorptivity(skin_eps: float, b: float, cos_t) -> np.ndarray:
    """Kirchhoff's absorptivity from Sandford-Robertson parameters: eps(theta) = eps g(b, theta)/G(b) (eq. A.1).

    Parameters
    ----------
    skin_eps : float
        The skin's normal emissivity [1].
    b : float
        The Sandford-Robertson b [1].
    cos_t : float or ndarray
        Cosine of the incidence angle [1].

    Returns
    -------
    ndarray
        The directional absorptivity [1].
    """
    return sr.directional_emissivity(sr.NP, skin_eps, b, sr.G(b), np.asarray(cos_t, float))


def check_discretisation(grid: ShellGrid, beam_radius_m: float, dwell_s: float, dt_s: float,
                         thickness_m: float | None = None) -> None:
    """Refuse (ValueError, one line) a run that cannot be right or cannot end: more than :data:`MAX_STEPS` time steps,
    a grid cell larger than :data:`MAX_CELL_PER_RADIUS` x the beam's radius (the spot averaged away: ``spacing_m
    10`` once gave 300.03 K under 35 kW), or a shell thicker than a tenth of the cylinder's radius (not thin).

    Parameters
    ----------
    grid : ShellGrid
        The grid.
    beam_radius_m : float
        The beam's 1/e^2 radius [m].
    dwell_s : float
        The dwell [s].
    dt_s : float
        The time step [s].
    thickness_m : float, optional
        The shell's thickness [m].
    """
    if thickness_m is not None and grid.radius_m and thickness_m > 0.1 * grid.radius_m:
        raise ValueError(f"thickness_m = {thickness_m:g} m is not a thin shell on a {grid.radius_m:g} m radius "
                         f"(the model needs thickness <= radius / 10 = {0.1 * grid.radius_m:g} m)")
    n_req = int(round(dwell_s / dt_s))
    if n_req > MAX_STEPS:
        raise ValueError(f"dt_s = {dt_s:g} s over dwell_s = {dwell_s:g} s is {n_req} time steps, more than {MAX_STEPS}: "
                         f"use dt_s >= {dwell_s / MAX_STEPS:.3g} s (the scheme is stable for any step)")
    cell = max(grid.dx, grid.dy)
    if cell > MAX_CELL_PER_RADIUS * beam_radius_m:
        raise ValueError(f"grid cell {cell:g} m cannot resolve the beam of radius {beam_radius_m:g} m: spacing_m must "
                         f"be <= radius / 2 = {MAX_CELL_PER_RADIUS * beam_radius_m:g} m")


def solve(grid: ShellGrid, skin: Skin, beam: Beam, dwell_s: float, dt_s: float, t0_k: float | None = None,
          alpha=None, sr_b: float = 0.0, theta: float = 1.0, save_every: int = 1, seed: int = 0,
          newton_tol_k: float = 1e-9, progress=None) -> HeatResult:
    # size: the model's inputs (grid, material, beam, time stepping), each one parameter
    """Integrate from the uniform ``t0_k`` [K] (default: the air's) over ``dwell_s`` [s] in steps of ``dt_s`` [s].
    ``alpha``: absorptivity (scalar) or None for Kirchhoff's from the skin's emissivity and ``sr_b``; ``theta``:
    1 backward Euler, 0.5 Crank-Nicolson; frames kept every ``save_every`` steps (and the last);
    ``progress(step, n_steps)``.

    Parameters
    ----------
    grid : ShellGrid
        The shell's cells.
    skin : Skin
        The skin (material, thickness, emissivity, losses).
    beam : Beam
        The laser.
    dwell_s : float
        The dwell [s].
    dt_s : float
        The time step [s].
    t0_k : float, optional
        The initial uniform temperature [K] (default: the air's).
    alpha : float, optional
        A fixed absorptivity [1] (None: Kirchhoff's).
    sr_b : float
        The Sandford-Robertson b of the absorptivity's angular law [1].
    theta : float
        The time scheme: 1 backward Euler, 0.5 Crank-Nicolson [1].
    save_every : int
        Keep one frame every so many steps [1].
    seed : int
        The seed of the pointing jitter.
    newton_tol_k : float
        The Newton iterations' tolerance [K].
    progress : callable, optional
        ``progress(step, n_steps)``.

    Returns
    -------
    HeatResult
    """
    _check_run(grid, skin, beam, dwell_s, dt_s, theta)
    m = skin.material
    A = grid.cell_area_m2
    n_cells = grid.nx * grid.ny
    C = m.density_kg_m3 * m.heat_capacity_j_kg_k * skin.thickness_m * A  # J/K per cell
    L = grid.laplacian(m.conductivity_w_m_k * skin.thickness_m)
    pts, nrm = grid.positions()
    centre = np.array([0.0, -(grid.radius_m or 0.0), 0.0])  # the spot centre: on the line facing the observer
    cos_t = beam.at(0.0).cos_incidence(nrm)
    a = _absorptivity_field(skin, beam, cos_t, alpha, sr_b)
    a_flat = a.ravel()
    rng = np.random.default_rng(seed)
    e1, e2 = _across_beam(beam.at(0.0).direction)
    steady = {}  # without jitter the beam's absorbed power per cell is one array while it is on

    def source(t, shift):
        if not beam.on_s <= t < beam.off_s:
            return np.zeros(n_cells)
        if beam.sweep is not None:  # the direction of this time: its incidence, absorptivity and footprint
            b = beam.at(t)
            a_t = _absorptivity_field(skin, b, b.cos_incidence(nrm), alpha, sr_b).ravel()
            return a_t * b.irradiance(pts, nrm, centre, shift).ravel() * A
        if beam.jitter_m > 0:
            return a_flat * beam.irradiance(pts, nrm, centre, shift).ravel() * A
        if "on" not in steady:
            steady["on"] = a_flat * beam.irradiance(pts, nrm, centre, shift).ravel() * A
        return steady["on"]

    rad = skin.radiating_faces * skin.emissivity * SIGMA * A
    conv = skin.convecting_faces * skin.h_w_m2_k * A
    T_env4 = skin.environment_k ** 4

    def loss(T):
        return rad * (T ** 4 - T_env4) + conv * (T - skin.air_k)

    n_steps = max(1, int(round(dwell_s / dt_s)))
    dt = dwell_s / n_steps
    T = np.full(n_cells, float(skin.air_k if t0_k is None else t0_k))
    times, frames = [0.0], [T.reshape(grid.ny, grid.nx).copy()]
    led = {k: np.zeros(n_steps) for k in ("absorbed_j", "stored_j", "lost_j", "conducted_out_j")}
    shift0 = np.zeros(3)
    s_old = source(0.0, shift0)
    # the Newton matrix's constant part (capacity, conduction, convection), factorised once: the whole matrix when
    # nothing radiates (one solve per step), else the preconditioner of conjugate gradients on the SPD Newton system
    J0 = (sparse.identity(n_cells, format="csc") * (C / dt + theta * conv) - theta * L).tocsc()
    lu = splinalg.splu(J0)
    for n in range(n_steps):
        t1 = (n + 1) * dt
        if beam.sweep is not None and beam.jitter_m > 0:  # the jitter across the beam of this step
            e1, e2 = _across_beam(beam.at(t1 - 0.5 * dt if theta == 1.0 else t1).direction)
        shift = (rng.normal(0, beam.jitter_m) * e1 + rng.normal(0, beam.jitter_m) * e2) if beam.jitter_m > 0 \
            else shift0
        s_new = source(t1 - 0.5 * dt if theta == 1.0 else t1, shift)  # backward Euler: the step's mid-time
        if theta == 1.0:
            s_old = s_new
        rhs_old = (1 - theta) * (L @ T + s_old - loss(T))

        def residual(Tk, Tn=T, s_new=s_new, rhs_old=rhs_old):  # R(T) = C (T - Tn)/dt - theta F(T) - (1 - theta) F(Tn)
            return C * (Tk - Tn) / dt - theta * (L @ Tk + s_new - loss(Tk)) - rhs_old

        Tk = _implicit_step(T, residual, lu, J0, theta * 4 * rad, rad == 0, newton_tol_k)
        led["absorbed_j"][n] = dt * np.sum(theta * s_new + (1 - theta) * s_old)
        led["stored_j"][n] = np.sum(C * (Tk - T))
        led["lost_j"][n] = dt * np.sum(theta * loss(Tk) + (1 - theta) * loss(T))
        led["conducted_out_j"][n] = -dt * np.sum(theta * (L @ Tk) + (1 - theta) * (L @ T))
        T, s_old = Tk, s_new
        if (n + 1) % save_every == 0 or n + 1 == n_steps:
            times.append(t1)
            frames.append(T.reshape(grid.ny, grid.nx).copy())
        if progress is not None:
            progress(n + 1, n_steps)
    res = HeatResult(grid, np.array(times), np.array(frames), led, a, solidus_k=float(m.solidus_k))
    _warn_if_melting(res, m)
    return res


def _check_run(grid: ShellGrid, skin: Skin, beam: Beam, dwell_s: float, dt_s: float, theta: float) -> None:
    """ValueError naming the first bad input of a run (the skin, the times, the beam, the scheme, the grid's
    resolution of the beam and of the heat's diffusion)."""
    skin.validate()
    for name, v in (("dwell_s", dwell_s), ("dt_s", dt_s), ("power_w", beam.power_w), ("radius_m", beam.radius_m)):
        if not (math.isfinite(v) and v > 0) and not (name == "power_w" and v == 0):
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    if not 0.5 <= theta <= 1.0:
        raise ValueError(f"theta must be in [0.5, 1] (0.5 Crank-Nicolson, 1 backward Euler), got {theta}")
    if beam.sweep is not None:
        ts, ds = (np.asarray(x, float) for x in beam.sweep)
        if ts.ndim != 1 or ds.shape != (len(ts), 3) or not (np.all(np.isfinite(ts)) and np.all(np.isfinite(ds))) \
                or np.any(np.diff(ts) <= 0) or np.any(np.linalg.norm(ds, axis=1) == 0):
            raise ValueError("beam sweep must be (increasing finite times, one finite non-zero direction each)")
    check_discretisation(grid, beam.radius_m, dwell_s, dt_s, skin.thickness_m)


def _absorptivity_field(skin: Skin, beam: Beam, cos_t, alpha, sr_b: float) -> np.ndarray:
    """The laser absorptivity per cell: ``alpha``, or Kirchhoff's from the emissivity, ``sr_b`` and the incidence;
    ValueError outside [0, 1] or where a beam with power would deposit nothing."""
    a = np.full(cos_t.shape, float(alpha)) if alpha is not None else absorptivity(skin.emissivity, sr_b, cos_t)
    if np.any((a < 0) | (a > 1)) or not np.all(np.isfinite(a)):
        raise ValueError(f"absorptivity must be within [0, 1], got {float(np.min(a))}..{float(np.max(a))}")
    if beam.power_w > 0 and not np.any(a > 0):
        raise ValueError("absorptivity is 0 everywhere: the beam would deposit nothing (Kirchhoff's absorptivity "
                         "follows the skin's emissivity; give alpha, or an emissivity > 0)")
    return a


def _across_beam(direction) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors across the beam (the axes of its pointing jitter)."""
    b_dir = np.asarray(direction, float) / np.linalg.norm(direction)
    e1 = np.cross(b_dir, [0.0, 0.0, 1.0]) if abs(b_dir[2]) < 0.9 else np.cross(b_dir, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(b_dir, e1)


def _implicit_step(T: np.ndarray, residual, lu, J0, rad4, linear: bool, tol_k: float) -> np.ndarray:
    """One implicit step: Newton on ``residual`` from ``T``. Linear (nothing radiates): one solve with the
    factorised constant part ``lu`` of the matrix ``J0``; else the chord method on it first (radiation's T^3 term is
    small against the capacity at ordinary steps, so it contracts fast), then conjugate gradients on the SPD Newton
    system J0 + diag(``rad4`` T^3) preconditioned by ``lu``."""
    Tk = T.copy()
    for it in range(50):
        R = residual(Tk)
        if linear:
            return _finite(Tk + lu.solve(-R))  # exact in one solve
        if it < 8:
            dT = lu.solve(-R)
        else:
            J = J0 + sparse.diags(rad4 * Tk ** 3)
            dT, info = splinalg.cg(J, -R, rtol=1e-13, atol=0.0, maxiter=500,
                                   M=splinalg.LinearOperator(J.shape, lu.solve))
            if info != 0:
                raise RuntimeError(f"heating: the Newton step's conjugate gradients did not converge ({info})")
        Tk = Tk + dT
        if np.max(np.abs(dT)) < tol_k:
            return _finite(Tk)
    raise RuntimeError("heating: Newton did not converge in 50 iterations")


def _finite(T: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(T)):
        raise ValueError("heating: non-finite temperature (check the inputs)")
    return T


def _warn_if_melting(res: HeatResult, m: SkinMaterial) -> None:
    """A MeltingWarning from the first time the skin passes the material's solidus (the model has no phase change)."""
    if np.any(res.above_solidus):
        k = int(np.argmax(res.above_solidus))
        warnings.warn(MeltingWarning(
            f"the skin reaches {float(res.peak_temperature_k.max()):.0f} K, above the solidus of {m.name} "
            f"({m.solidus_k:.0f} K) from t = {float(res.times_s[k]):g} s: the model (no phase change) is not valid "
            "there"), stacklevel=3)


# --------------------------------------------------------------------------- closed forms (the checks)
def plate_temperature_rise(r_m, t_s, absorbed_w: float, radius_m: float, material: SkinMaterial,
                           thickness_m: float):
    """Closed-form temperature rise [K] of an infinite thin plate without losses under a Gaussian source switched
    on at t = 0 (absorbed power ``absorbed_w`` [W], 1/e^2 radius ``radius_m``): the instantaneous-source Green's
    function integrated over time. With s^2 = w^2/4 and kappa = k/(rho c)::

        dT(r, t) = alpha P / (4 pi k d) [E1(r^2 / (2 (s^2 + 2 kappa t))) - E1(r^2 / (2 s^2))]

    and at r = 0 its limit alpha P / (4 pi k d) ln(1 + 2 kappa t / s^2).

    Parameters
    ----------
    r_m : float or ndarray
        Distance from the beam's axis [m].
    t_s : float or ndarray
        Time since the source came on [s].
    absorbed_w : float
        Absorbed power [W].
    radius_m : float
        The beam's 1/e^2 radius [m].
    material : SkinMaterial
        The plate's material (k, rho, c).
    thickness_m : float
        The plate's thickness [m].

    Returns
    -------
    ndarray
        The temperature rise [K].
    """
    r = np.asarray(r_m, float)
    t = np.asarray(t_s, float)
    s2 = radius_m ** 2 / 4
    kd = material.conductivity_w_m_k * thickness_m
    kappa = material.diffusivity_m2_s
    s2t = s2 + 2 * kappa * t
    with np.errstate(divide="ignore", invalid="ignore"):
        val = np.where(r > 0, exp1(r * r / (2 * s2t)) - exp1(np.where(r > 0, r * r, 1.0) / (2 * s2)),
                       np.log(s2t / s2))
    return absorbed_w / (4 * math.pi * kd) * val


def plate_steady_rise(r_m, absorbed_w: float, radius_m: float, k_d_w_k: float, loss_w_m2_k: float):
    """Steady temperature rise [K] of an infinite thin plate with a linear loss ``loss_w_m2_k`` (h_eff = the sum over
    faces of h + 4 eps sigma T^3) under the Gaussian source: k d lap T - h_eff T + q = 0, by the Hankel transform::

        dT(r) = alpha P / (2 pi k d) int_0^inf exp(-q^2 s^2 / 2) q J0(q r) / (q^2 + m^2) dq,  m^2 = h_eff / (k d)

    (at r = 0: alpha P / (4 pi k d) exp(m^2 s^2 / 2) E1(m^2 s^2 / 2)).

    Parameters
    ----------
    r_m : float or ndarray
        Distance from the beam's axis [m].
    absorbed_w : float
        Absorbed power [W].
    radius_m : float
        The beam's 1/e^2 radius [m].
    k_d_w_k : float
        Conductivity x thickness [W K-1].
    loss_w_m2_k : float
        The linearised loss coefficient h_eff [W m-2 K-1].

    Returns
    -------
    ndarray
        The steady temperature rise [K].
    """
    from scipy.special import exp1, j0  # lazy: loads NumPy only where it is used

    s2 = radius_m ** 2 / 4
    m2 = loss_w_m2_k / k_d_w_k
    pref = absorbed_w / (2 * math.pi * k_d_w_k)
    out = []
    for r in np.atleast_1d(np.asarray(r_m, float)):
        if r == 0:
            out.append(absorbed_w / (4 * math.pi * k_d_w_k) * math.exp(m2 * s2 / 2) * exp1(m2 * s2 / 2))
            continue
        f = lambda q, r=r: math.exp(-q * q * s2 / 2) * q * j0(q * r) / (q * q + m2)  # noqa: E731
        v, _ = integrate.quad(f, 0, 12 / math.sqrt(s2), limit=400)
        out.append(pref * v)
    return np.array(out)


# --------------------------------------------------------------------------- onto the target mesh
def texture(result: HeatResult, k: int, length_m: float, spot_height_m: float, segments: int,
            rows: int | None = None, outside_k: float | None = None) -> np.ndarray:
    """Frame ``k`` of a cylinder run as a ``temperature_map`` texture [K] over the missile mesh's UVs (the layout of
    :mod:`mitsuba_ir.physics.mesh_uv`: a mesh of ``segments`` facets, ``length_m`` long, the spot centre
    ``spot_height_m`` above its bottom end; row 0 at v = 0): one column per grid cell around, ``rows`` rows along
    (default: the grid's spacing over the whole length), the temperature outside the computed stretch ``outside_k``
    (default: that frame's value at the stretch's ends, which are insulated).

    Parameters
    ----------
    result : HeatResult
        A cylinder run.
    k : int
        The frame's index.
    length_m : float
        The mesh's length [m].
    spot_height_m : float
        The spot centre's height above the mesh's bottom end [m].
    segments : int
        The mesh's facets around [1].
    rows : int, optional
        Texture rows along the axis [1].
    outside_k : float, optional
        Temperature outside the computed stretch [K].

    Returns
    -------
    ndarray, shape (rows, columns)
        The texture [K].
    """
    g = result.grid
    if not g.periodic:
        raise ValueError("texture: a cylinder run is needed (ShellGrid.cylinder)")
    T = result.T[k]
    n_rows = int(rows or max(2, round(length_m / g.dy)))
    phi_h = UV.azimuth_from_facing(UV.texel_centres(g.nx), segments)  # the grid's azimuth: 0 faces the observer
    x = (phi_h + math.pi) % (2 * math.pi) - math.pi  # (-pi, pi]
    xs = g.x_m / g.radius_m
    # periodic interpolation around: extend the grid by one cell on each side
    xs_ext = np.concatenate([[xs[-1] - 2 * math.pi], xs, [xs[0] + 2 * math.pi]])
    y = UV.texel_centres(n_rows) * length_m - spot_height_m
    out = np.empty((n_rows, g.nx), np.float32)
    col = np.empty((g.ny, g.nx))
    for i in range(g.ny):
        row = T[i]
        col[i] = np.interp(x, xs_ext, np.concatenate([[row[-1]], row, [row[0]]]))
    lo_fill = col[0] if outside_k is None else np.full(g.nx, outside_k)
    hi_fill = col[-1] if outside_k is None else np.full(g.nx, outside_k)
    for j in range(g.nx):
        out[:, j] = np.interp(y, g.y_m, col[:, j], left=lo_fill[j], right=hi_fill[j])
    return out
