//! One evaluation of the right-hand side `(Dρ/Dt, Du/Dt)` at a given fluid state.
//!
//! Three neighbour passes, each a per-particle gather (`par_iter_mut`, every particle writes
//! only its own slot, fixed neighbour order), so the result is bitwise independent of the
//! number of threads:
//!
//! 1. walls: Adami extrapolation `p_w`, `ρ_w`, `ũ_w` from fluid neighbours
//!    ([`crate::boundary::adami`]);
//! 2. fluid: renormalisation matrix `A_i` and renormalised density gradient `⟨∇ρ⟩ᴸ_i`
//!    ([`crate::physics::renormalisation`]), fluid and wall neighbours;
//! 3. fluid: continuity with the δ-term and momentum with pressure, gravity, artificial
//!    viscosity and damping ([`crate::physics`]).
//!
//! Neighbour lists are rebuilt once per evaluation from a cell list with cells of side `2h`
//! and reused by the three passes.

use crate::boundary::adami::{Extrapolation, WallSlip};
use crate::kernel::WendlandC2;
use crate::math::{Mat2, Real, Vec2};
use crate::neighbors::{CellList, NeighborLists};
use crate::physics::damping::{self, DampingZone};
use crate::physics::equation_of_state::LinearEos;
use crate::physics::{continuity, density_diffusion, momentum, renormalisation, viscosity};
use rayon::prelude::*;
use std::time::Instant;

/// Model parameters that the passes need.
#[derive(Debug, Clone)]
pub struct Model {
    /// Kernel (holds `h`).
    pub kernel: WendlandC2,
    /// Equation of state (holds `c0`, `ρ0`).
    pub eos: LinearEos,
    /// Lattice spacing; wall particle volume is `dx²`.
    pub dx: Real,
    /// Gravity vector [m/s²].
    pub gravity: Vec2,
    /// δ-term coefficient.
    pub delta: Real,
    /// Artificial viscosity coefficient.
    pub alpha: Real,
    /// Wall slip condition.
    pub wall_slip: WallSlip,
    /// Clamp wall pressure at zero from below.
    pub clamp_wall_pressure: bool,
    /// Damping zones.
    pub damping: Vec<DampingZone>,
    /// Verlet skin added to the support for the neighbour lists [m] (0: rebuild every
    /// evaluation).
    pub skin: Real,
}

/// A fluid state to evaluate.
#[derive(Clone, Copy)]
pub struct StateRef<'a> {
    /// Positions.
    pub pos: &'a [Vec2],
    /// Velocities.
    pub vel: &'a [Vec2],
    /// Densities.
    pub rho: &'a [Real],
    /// Masses.
    pub mass: &'a [Real],
}

/// Buffers reused across evaluations (no allocation after the first few steps).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Fluid positions followed by wall positions.
    pub all_pos: Vec<Vec2>,
    /// Number of fluid particles at the head of `all_pos`.
    pub n_fluid: usize,
    /// Cell list over `all_pos`.
    pub cells: CellList,
    /// Fluid neighbours (fluid and wall indices into `all_pos`).
    pub fluid_neighbors: NeighborLists,
    /// Wall neighbours (fluid indices only).
    pub wall_neighbors: NeighborLists,
    /// Fluid pressure.
    pub pressure: Vec<Real>,
    /// Fluid volume `m/ρ`.
    pub volume: Vec<Real>,
    /// Wall pressure (Adami).
    pub wall_pressure: Vec<Real>,
    /// Wall density from the EOS of `wall_pressure`.
    pub wall_density: Vec<Real>,
    /// Wall velocity for the no-slip viscous term.
    pub wall_velocity: Vec<Vec2>,
    /// Renormalised density gradient.
    pub grad_rho: Vec<Vec2>,
    /// Whether `L_i` was the inverse (true) or the identity fallback.
    pub l_inverted: Vec<bool>,
    /// Fluid positions at the last neighbour-list build.
    pub reference_pos: Vec<Vec2>,
    /// List radius (support + skin) of the last build; 0 before the first.
    pub built_radius: Real,
    /// Grid bounds.
    pub cells_bounds: (Vec2, Vec2),
    /// Number of list rebuilds and reuses (diagnostics).
    pub rebuilds: u64,
    /// See `rebuilds`.
    pub reuses: u64,
}

impl Workspace {
    /// Buffers for `n_fluid` fluid and the given walls, with a grid over `domain`.
    pub fn new(n_fluid: usize, walls: &[Vec2], domain: [Real; 4], h: Real) -> Self {
        let mut all_pos = vec![Vec2::ZERO; n_fluid];
        all_pos.extend_from_slice(walls);
        let m = walls.len();
        Self {
            all_pos,
            n_fluid,
            cells: CellList::new(
                Vec2::new(domain[0], domain[1]),
                Vec2::new(domain[2], domain[3]),
                2.0 * h,
            ),
            reference_pos: Vec::new(),
            built_radius: 0.0,
            cells_bounds: (Vec2::new(domain[0], domain[1]), Vec2::new(domain[2], domain[3])),
            rebuilds: 0,
            reuses: 0,
            fluid_neighbors: NeighborLists::default(),
            wall_neighbors: NeighborLists::default(),
            pressure: vec![0.0; n_fluid],
            volume: vec![0.0; n_fluid],
            wall_pressure: vec![0.0; m],
            wall_density: vec![0.0; m],
            wall_velocity: vec![Vec2::ZERO; m],
            grad_rho: vec![Vec2::ZERO; n_fluid],
            l_inverted: vec![false; n_fluid],
        }
    }

    /// Copies fluid positions in; rebuilds the cell list and both neighbour lists when a
    /// particle may have crossed into the support since the last build.
    ///
    /// Lists hold every pair closer than `radius + skin` (Verlet lists). They stay valid while
    /// no fluid particle has moved more than `skin / 2` since the build (two particles closing
    /// in on each other then still cannot get closer than `radius` unlisted; walls are fixed).
    /// Each list is sorted by particle index and every pass skips pairs at `r ≥ radius`, so
    /// the sums run over exactly the pairs within the support in a canonical order: results do
    /// not depend on when the lists were last built — which keeps restarts bitwise exact.
    pub fn update_neighbors(&mut self, pos: &[Vec2], radius: Real, skin: Real) {
        let n = self.n_fluid;
        self.all_pos[..n].copy_from_slice(pos);
        let fresh = self.built_radius != radius + skin || self.reference_pos.len() != n;
        if !fresh {
            let max_disp2 = self
                .reference_pos
                .par_iter()
                .zip(pos.par_iter())
                .map(|(a, b)| (*a - *b).length_squared())
                .reduce(|| 0.0, Real::max);
            if 4.0 * max_disp2 < skin * skin {
                self.reuses += 1;
                return;
            }
        }
        self.rebuilds += 1;
        let list_radius = radius + skin;
        if self.cells.cell_size() < list_radius {
            let (lo, hi) = self.cells_bounds;
            self.cells = CellList::new(lo, hi, list_radius);
        }
        self.cells.build(&self.all_pos);
        self.fluid_neighbors
            .rebuild(&self.cells, &self.all_pos, n, list_radius, |_| true);
        let wall_part = &self.all_pos[n..];
        self.wall_neighbors.rebuild_for_points(
            &self.cells,
            &self.all_pos,
            wall_part,
            list_radius,
            |j| (j as usize) < n,
        );
        self.fluid_neighbors.sort_each();
        self.wall_neighbors.sort_each();
        self.reference_pos.clear();
        self.reference_pos.extend_from_slice(pos);
        self.built_radius = list_radius;
    }
}

/// Pass 1: wall pressure, density and velocity from the current fluid state.
pub fn wall_pass(model: &Model, s: StateRef<'_>, ws: &mut Workspace) {
    let n = ws.n_fluid;
    let k = model.kernel;
    let g = model.gravity; // a_w = 0 for a fixed tank
    let support_sq = k.support_sq();
    let all_pos = &ws.all_pos;
    let lists = &ws.wall_neighbors;
    let pressure = &ws.pressure;
    ws.wall_pressure
        .par_iter_mut()
        .zip(ws.wall_velocity.par_iter_mut())
        .enumerate()
        .for_each(|(w, (p_w, u_w))| {
            let r_w = all_pos[n + w];
            let mut acc = Extrapolation::default();
            for &f in lists.of(w) {
                let f = f as usize;
                let r_wf = r_w - s.pos[f];
                let r2 = r_wf.length_squared();
                if r2 >= support_sq {
                    continue;
                }
                let wv = k.value(r2.sqrt());
                acc.add(wv, pressure[f], s.rho[f], s.vel[f], r_wf, g);
            }
            let (p, u) = acc.finish(model.clamp_wall_pressure);
            *p_w = p;
            *u_w = u;
        });
    let eos = model.eos;
    ws.wall_density
        .par_iter_mut()
        .zip(ws.wall_pressure.par_iter())
        .for_each(|(rho, &p)| *rho = eos.density(p));
}

/// Pass 2: renormalised density gradient of every fluid particle.
pub fn gradient_pass(model: &Model, s: StateRef<'_>, ws: &mut Workspace) {
    let n = ws.n_fluid;
    let k = model.kernel;
    let v_wall = model.dx * model.dx;
    let support_sq = k.support_sq();
    let (all_pos, lists, volume, wall_density) = (
        &ws.all_pos,
        &ws.fluid_neighbors,
        &ws.volume,
        &ws.wall_density,
    );
    ws.grad_rho
        .par_iter_mut()
        .zip(ws.l_inverted.par_iter_mut())
        .enumerate()
        .for_each(|(i, (grad, used))| {
            let r_i = s.pos[i];
            let rho_i = s.rho[i];
            let mut a = Mat2::ZERO;
            let mut raw = Vec2::ZERO;
            for &j in lists.of(i) {
                let j = j as usize;
                let r_ij = r_i - all_pos[j];
                let r2 = r_ij.length_squared();
                if r2 >= support_sq {
                    continue;
                }
                let gw = r_ij * k.derivative_over_r(r2.sqrt());
                let (v_j, rho_j) = if j < n {
                    (volume[j], s.rho[j])
                } else {
                    (v_wall, wall_density[j - n])
                };
                a += renormalisation::matrix_pair(gw, -r_ij, v_j);
                raw += gw * ((rho_j - rho_i) * v_j);
            }
            let (l, inverted) = renormalisation::correction_matrix(a);
            *grad = l * raw;
            *used = inverted;
        });
}

/// Pass 3: `Dρ/Dt` and `Du/Dt` of every fluid particle.
pub fn force_pass(
    model: &Model,
    s: StateRef<'_>,
    ws: &Workspace,
    drho: &mut [Real],
    acc: &mut [Vec2],
) {
    let n = ws.n_fluid;
    let k = model.kernel;
    let h = k.h();
    let h2 = h * h;
    let v_wall = model.dx * model.dx;
    let c0 = model.eos.c0;
    let rho0 = model.eos.rho0;
    let delta_coef = model.delta * h * c0;
    let visc_coef = model.alpha * h * c0 * rho0;
    let no_slip = model.wall_slip == WallSlip::NoSlip;
    let support_sq = k.support_sq();
    let zones = &model.damping[..];
    drho.par_iter_mut()
        .zip(acc.par_iter_mut())
        .enumerate()
        .for_each(|(i, (drho_i, acc_i))| {
            let r_i = s.pos[i];
            let u_i = s.vel[i];
            let rho_i = s.rho[i];
            let p_i = ws.pressure[i];
            let g_i = ws.grad_rho[i];
            let mut div = 0.0;
            let mut diff = 0.0;
            let mut fp = Vec2::ZERO;
            let mut visc = Vec2::ZERO;
            for &j in ws.fluid_neighbors.of(i) {
                let j = j as usize;
                let r_ij = r_i - ws.all_pos[j];
                let r2 = r_ij.length_squared();
                if r2 >= support_sq {
                    continue;
                }
                let fac = k.derivative_over_r(r2.sqrt());
                let gw = r_ij * fac;
                let r_ji = -r_ij;
                if j < n {
                    let v_j = ws.volume[j];
                    let u_j = s.vel[j];
                    div += continuity::divergence_pair(u_i - u_j, gw, v_j);
                    let psi = density_diffusion::psi(rho_i, s.rho[j], g_i, ws.grad_rho[j], r_ji);
                    diff += density_diffusion::diffusion_pair_factored(psi, fac, v_j);
                    fp += momentum::pressure_pair(p_i, ws.pressure[j], gw, v_j);
                    visc += gw * (viscosity::pi_ij(u_j - u_i, r_ji, r2, h2) * v_j);
                } else {
                    let w = j - n;
                    // Wall velocity is zero in the continuity term (fixed tank).
                    div += continuity::divergence_pair(u_i, gw, v_wall);
                    fp += momentum::pressure_pair(p_i, ws.wall_pressure[w], gw, v_wall);
                    if no_slip {
                        let u_w = ws.wall_velocity[w];
                        visc += gw * (viscosity::pi_ij(u_w - u_i, r_ji, r2, h2) * v_wall);
                    }
                }
            }
            *drho_i = rho_i * div + delta_coef * diff;
            let inv_rho = 1.0 / rho_i;
            let beta = if zones.is_empty() {
                0.0
            } else {
                damping::coefficient(zones, r_i)
            };
            *acc_i = -fp * inv_rho + model.gravity + visc * (visc_coef * inv_rho) - u_i * beta;
        });
}

/// Wall-clock timings of the step stages, accumulated [s].
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// Cell list, neighbour lists, pressure and volume.
    pub neighbors: f64,
    /// Adami wall pass.
    pub walls: f64,
    /// `L` matrix and density gradient.
    pub gradient: f64,
    /// Continuity, δ-term, momentum.
    pub forces: f64,
    /// Predictor, corrector, time step and checks.
    pub integration: f64,
}

/// Full evaluation: neighbour lists, then the three passes. Writes `drho` and `acc` and adds
/// the time of each stage to `times`.
pub fn evaluate(
    model: &Model,
    s: StateRef<'_>,
    ws: &mut Workspace,
    drho: &mut [Real],
    acc: &mut [Vec2],
    times: &mut StageTimes,
) {
    let t0 = Instant::now();
    ws.update_neighbors(s.pos, model.kernel.support(), model.skin);
    let eos = model.eos;
    ws.pressure
        .par_iter_mut()
        .zip(ws.volume.par_iter_mut())
        .enumerate()
        .for_each(|(i, (p, v))| {
            *p = eos.pressure(s.rho[i]);
            *v = s.mass[i] / s.rho[i];
        });
    let t1 = Instant::now();
    wall_pass(model, s, ws);
    let t2 = Instant::now();
    gradient_pass(model, s, ws);
    let t3 = Instant::now();
    force_pass(model, s, ws, drho, acc);
    let t4 = Instant::now();
    times.neighbors += (t1 - t0).as_secs_f64();
    times.walls += (t2 - t1).as_secs_f64();
    times.gradient += (t3 - t2).as_secs_f64();
    times.forces += (t4 - t3).as_secs_f64();
}
