//! The simulation: owns the particle state and buffers, validates input, advances in time,
//! detects divergence, and answers diagnostics (probes, energies).
//!
//! Divergence is detected after every step: a non-finite position, velocity or density, a
//! density ratio `ρ/ρ0` outside the band (default [0.75, 1.25] — at the Mach number 0.1 this
//! solver is run at, density varies by ≈ 1 % and impact peaks by ≈ 10 %; a 25 % change means
//! the weakly compressible model has broken down), or a fluid particle outside the domain. The
//! error names the step, time and particle, and the state is kept as it was for inspection;
//! further steps are refused.
//!
//! Domain (default): the bounding box of all initial particles, enlarged by `2h` at the sides
//! and bottom and by the box height (at least `1 m`) at the top when there are walls (a fluid
//! particle beyond the wall layers has crossed a wall); enlarged by the box's largest extent on
//! every side when there are none.
//!
//! Open faces (`open_faces`, [`crate::outflow`]): a fluid particle past an open face is
//! removed after the step's advance, before the checks, and counted in the outflow ledger
//! ([`Simulation::outflow`]); it is never a divergence. The remaining particles keep their
//! order (ids compacted; [`Simulation::particle_ids`] gives each one's original id).
//!
//! The largest speed over the run, `max |u_i|` over every particle at the end of every step
//! (the value the CFL step reads), is kept as [`Simulation::max_speed`];
//! [`Simulation::max_mach`] is it over `c0` (the weakly compressible model needs `Ma < 0.1`
//! for density variations below 1 %, docs/method.md §14).
//!
//! One implementation for 2D and 3D: `Simulation<N>` with `N = 2` (the default) or `N = 3`
//! (positions `(x, y[, z])`, y up; masses `ρ dx^N`).

use crate::dim::{Bounds, Dim, Dims, Vector, VectorOf};
use crate::error::{ConfigError, Diverged, DivergenceKind};
use crate::forces::{self, Model, StageTimes, StateRef, Workspace};
use crate::free_surface::{self, SurfacePoint};
use crate::integrator::predictor_corrector::PredictorCorrector;
use crate::integrator::rk4::Rk4;
use crate::integrator::{self, timestep, Stepper, TimeIntegrator};
use crate::kernel::{Kernel, WendlandC2, WendlandC4};
use crate::lanes::Isa;
use crate::math::Real;
use crate::neighbors::CellList;
use crate::outflow::{OpenFaces, Outflow};
use crate::params::{Domain, Gravity, Integrator, KernelKind, Reals, Viscosity};
pub use crate::params::{Params, H_FACTOR_RANGE};
use crate::periodic::{Images, Periodic, Symmetry};
use crate::physics::energy;
use crate::physics::equation_of_state::LinearEos;
use crate::state::{FieldValues, FluidState};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Largest number of grid cells the domain may need (guards against a tiny `dx` or a huge
/// domain exhausting memory).
pub const MAX_CELLS: usize = 50_000_000;

/// Initial particle data, in dimension `N`.
#[derive(Debug, Clone, Default)]
pub struct InitialState<const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// Fluid positions.
    pub fluid_positions: Vec<VectorOf<N>>,
    /// Wall positions.
    pub wall_positions: Vec<VectorOf<N>>,
    /// Fluid velocities (empty: zeros).
    pub fluid_velocities: Vec<VectorOf<N>>,
    /// Fluid pressure (empty: zeros).
    pub fluid_pressure: Vec<Real>,
    /// Fluid masses (empty: `ρ_i(0) dx^N`). Used by restarts to carry masses over exactly.
    pub fluid_masses: Vec<Real>,
    /// Fluid densities overriding `fluid_pressure` (empty: from the EOS). Used by restarts.
    pub fluid_densities: Vec<Real>,
    /// Original id (label) of each fluid particle, strictly increasing (empty: `0..N`). Used
    /// by restarts of runs that removed particles through open faces.
    pub fluid_ids: Vec<u64>,
    /// The outflow ledger so far (default: nothing removed). Used by restarts.
    pub outflow: Outflow<N>,
    /// The largest speed so far [m/s] (default 0; the state's own is taken into account).
    /// Used by restarts.
    pub max_speed: Real,
}

/// A δ-SPH simulation in `N` dimensions (2 or 3).
pub struct Simulation<const N: usize = 2>
where
    Dims<N>: Dim,
{
    model: Model<N>,
    domain: Bounds<Dims<N>>,
    /// Every per-particle array (the field registry of [`crate::state`]).
    fluid: FluidState<N>,
    wall_pos: Vec<VectorOf<N>>,
    ws: Workspace<N>,
    time: Real,
    n_steps: u64,
    dt: Real,
    diverged: Option<Diverged>,
    pool: rayon::ThreadPool,
    stage_times: StageTimes,
    /// Storage slot of each particle id.
    slots: Vec<u32>,
    reorders: u64,
    /// The RK4 integrator and its stage sums (empty unless `integrator = "rk4"`).
    rk4: Rk4<N>,
    /// Periodic axes and symmetry planes (crate::periodic).
    images: Images<N>,
    /// Open faces of the domain.
    open: OpenFaces,
    /// Original id of each particle, in id order.
    labels: Vec<u64>,
    /// What left through the open faces.
    outflow: Outflow<N>,
    /// Largest speed at the end of any step so far [m/s].
    max_speed: Real,
}

/// `(x, y[, z])` with every component, for messages.
fn point<V: Vector>(p: V) -> String {
    let c: Vec<String> = (0..V::DIM).map(|a| format!("{}", p.component(a))).collect();
    format!("({})", c.join(", "))
}

fn check_finite_vecs<V: Vector>(name: &str, v: &[V]) -> Result<(), ConfigError> {
    if let Some((i, p)) = v.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(ConfigError::new(
            name,
            format!("row {i} is {}; all values must be finite", point(*p)),
        ));
    }
    Ok(())
}

fn bounding_box<V: Vector>(points: impl Iterator<Item = V>) -> (V, V) {
    points.fold(
        (V::splat(Real::INFINITY), V::splat(Real::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    )
}

impl<const N: usize> Simulation<N>
where
    Dims<N>: Dim,
{
    /// Validates the input and builds a simulation at `t = 0`. The right-hand side is
    /// evaluated once at the initial state.
    pub fn new(init: InitialState<N>, params: Params) -> Result<Self, ConfigError> {
        params.validate()?;
        params.check_dimension::<N>()?;
        // The gravity in use, written back in this dimension (the 2D default stands for
        // (0, −9.81, 0) in 3D): `params()` and a restart from it see what runs.
        let mut params = params;
        let g = params.gravity_of::<N>()?;
        params.gravity = Gravity(Reals::new(&(0..N).map(|a| g[a]).collect::<Vec<_>>()));
        let n = init.fluid_positions.len();
        init.outflow.check()?;
        if n == 0 && init.outflow.count == 0 {
            return Err(ConfigError::new(
                "fluid_positions",
                "got 0 particles; need at least one fluid particle",
            ));
        }
        let labels: Vec<u64> = if init.fluid_ids.is_empty() {
            (0..n as u64).collect()
        } else {
            if init.fluid_ids.len() != n {
                return Err(ConfigError::new(
                    "fluid_ids",
                    format!(
                        "has {} entries; must match fluid_positions ({n})",
                        init.fluid_ids.len()
                    ),
                ));
            }
            if let Some(k) = init.fluid_ids.windows(2).position(|w| w[0] >= w[1]) {
                return Err(ConfigError::new(
                    "fluid_ids",
                    format!(
                        "entries {k} and {} are {} and {}; ids must be strictly increasing \
                         (particles in id order)",
                        k + 1,
                        init.fluid_ids[k],
                        init.fluid_ids[k + 1]
                    ),
                ));
            }
            init.fluid_ids.clone()
        };
        if !(init.max_speed.is_finite() && init.max_speed >= 0.0) {
            return Err(ConfigError::new(
                "max_speed",
                format!("got {}; must be a finite number >= 0", init.max_speed),
            ));
        }
        let open = params.open_faces_of::<N>()?;
        check_finite_vecs("fluid_positions", &init.fluid_positions)?;
        check_finite_vecs("wall_positions", &init.wall_positions)?;
        let vel = if init.fluid_velocities.is_empty() {
            vec![VectorOf::<N>::ZERO; n]
        } else {
            if init.fluid_velocities.len() != n {
                return Err(ConfigError::new(
                    "fluid_velocities",
                    format!(
                        "has {} rows; must match fluid_positions ({n})",
                        init.fluid_velocities.len()
                    ),
                ));
            }
            check_finite_vecs("fluid_velocities", &init.fluid_velocities)?;
            crate::consistency::check_velocities(&init.fluid_velocities, params.c0)?;
            init.fluid_velocities.clone()
        };
        let eos = LinearEos {
            c0: params.c0,
            rho0: params.rho0,
        };
        if !init.fluid_densities.is_empty() && !init.fluid_pressure.is_empty() {
            return Err(ConfigError::new(
                "fluid_pressure",
                "given together with fluid_densities, which would override it; give one of them",
            ));
        }
        let rho: Vec<Real> = if !init.fluid_densities.is_empty() {
            if init.fluid_densities.len() != n {
                return Err(ConfigError::new(
                    "fluid_densities",
                    format!(
                        "has {} entries; must match fluid_positions ({n})",
                        init.fluid_densities.len()
                    ),
                ));
            }
            init.fluid_densities.clone()
        } else if init.fluid_pressure.is_empty() {
            vec![params.rho0; n]
        } else {
            if init.fluid_pressure.len() != n {
                return Err(ConfigError::new(
                    "fluid_pressure",
                    format!(
                        "has {} entries; must match fluid_positions ({n})",
                        init.fluid_pressure.len()
                    ),
                ));
            }
            if let Some((i, p)) = init
                .fluid_pressure
                .iter()
                .enumerate()
                .find(|(_, p)| !p.is_finite())
            {
                return Err(ConfigError::new(
                    "fluid_pressure",
                    format!("entry {i} is {p}; all values must be finite"),
                ));
            }
            init.fluid_pressure
                .iter()
                .map(|&p| eos.density(p))
                .collect()
        };
        let (lo_band, hi_band) = params.density_band;
        for (i, &r) in rho.iter().enumerate() {
            let ratio = r / params.rho0;
            if !(ratio >= lo_band && ratio <= hi_band) {
                let what = if init.fluid_densities.is_empty() {
                    "fluid_pressure"
                } else {
                    "fluid_densities"
                };
                return Err(ConfigError::new(
                    what,
                    format!(
                        "particle {i} starts at rho/rho0 = {ratio:.4}, outside density_band \
                         [{lo_band}, {hi_band}]; lower the pressure or raise c0"
                    ),
                ));
            }
        }
        let mass: Vec<Real> = if init.fluid_masses.is_empty() {
            // ρ dx^N, multiplied left to right ((ρ·dx)·dx in 2D).
            rho.iter()
                .map(|&r| (0..N).fold(r, |m, _| m * params.dx))
                .collect()
        } else {
            if init.fluid_masses.len() != n
                || init
                    .fluid_masses
                    .iter()
                    .any(|m| !(m.is_finite() && *m > 0.0))
            {
                return Err(ConfigError::new(
                    "fluid_masses",
                    format!("need {n} finite positive masses"),
                ));
            }
            init.fluid_masses.clone()
        };
        let h = params.h();
        let axes = params.periodic_axes::<N>()?;
        if let Some(a) = axes.iter().position(|&p| p) {
            if params.domain.is_none() {
                return Err(ConfigError::new(
                    ["periodic_x", "periodic_y", "periodic_z"][a],
                    if N == 3 {
                        "needs an explicit domain (its width along the axis is the period); set domain = [xmin, ymin, zmin, xmax, ymax, zmax]"
                    } else {
                        "needs an explicit domain (its width along the axis is the period); set domain = [xmin, ymin, xmax, ymax]"
                    },
                ));
            }
        }
        let symmetry = Symmetry::new(
            params.symmetry_planes::<N>()?,
            axes,
            g,
            &init.fluid_positions,
            &init.wall_positions,
            params.dx,
            !init.fluid_masses.is_empty(),
        )?;
        let mut domain = match params.domain_of::<N>()? {
            Some(d) => d,
            None => {
                let (lo, hi) = bounding_box(
                    init.fluid_positions
                        .iter()
                        .chain(&init.wall_positions)
                        .copied(),
                );
                let ext = hi - lo;
                if init.wall_positions.is_empty() {
                    let m = ext.max_element().max(10.0 * h);
                    Bounds {
                        lo: lo - VectorOf::<N>::splat(m),
                        hi: hi + VectorOf::<N>::splat(m),
                    }
                } else {
                    // y is up: the top gets the box height (at least 1 m), the other sides 2h.
                    Bounds {
                        lo: VectorOf::<N>::from_fn(|a| lo[a] - 2.0 * h),
                        hi: VectorOf::<N>::from_fn(|a| {
                            if a == 1 {
                                hi[a] + ext[a].max(1.0)
                            } else {
                                hi[a] + 2.0 * h
                            }
                        }),
                    }
                }
            }
        };
        if let (Some(s), None) = (symmetry, params.domain) {
            // The default domain ends at a symmetry plane (nothing is simulated beyond it);
            // a plane beyond the default domain is refused below.
            for (a, pl) in s.planes.iter().enumerate() {
                if let Some(pl) = pl {
                    if pl.keep_below {
                        domain.hi[a] = domain.hi[a].min(pl.at);
                    } else {
                        domain.lo[a] = domain.lo[a].max(pl.at);
                    }
                }
            }
        }
        if let Some(s) = symmetry {
            s.check_domain(&domain)?;
        }
        // The domain in use, written back (a default one is the initial bounding box, which a
        // restart from a later state would not reproduce).
        params.domain = Some(Domain(Reals::new(&domain.to_vec())));
        if let Some((i, p)) = init
            .fluid_positions
            .iter()
            .enumerate()
            .find(|(_, p)| domain.is_outside(**p))
        {
            return Err(ConfigError::new(
                "fluid_positions",
                format!(
                    "particle {i} at {} lies outside domain {:?}",
                    point(*p),
                    domain.to_vec()
                ),
            ));
        }
        let cells_needed = domain.cells_needed(2.0 * h);
        if cells_needed > MAX_CELLS as Real {
            return Err(ConfigError::new(
                "domain",
                format!(
                    "needs {cells_needed:.0} cells of side 2h = {:.3e} m, more than {MAX_CELLS}; use a smaller domain or a larger dx",
                    2.0 * h
                ),
            ));
        }
        let periodic = Periodic::new(axes, domain, 2.0 * h, &init.wall_positions)?;
        let images = Images { periodic, symmetry };
        if images.is_some() && n > Periodic::<N>::max_fluid(init.wall_positions.len()) {
            return Err(ConfigError::new(
                "fluid_positions",
                format!(
                    "{n} particles; periodic and symmetric runs support at most {}",
                    Periodic::<N>::max_fluid(init.wall_positions.len())
                ),
            ));
        }
        let mut init = init;
        if let Some(p) = periodic {
            // A particle exactly on the upper side belongs to the lower one.
            for q in &mut init.fluid_positions {
                *q = p.wrap(*q);
            }
        }
        crate::consistency::check_geometry(
            &init.fluid_positions,
            &init.wall_positions,
            params.dx,
            !init.fluid_masses.is_empty(),
        )?;

        let threads = params.threads.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        });
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| {
                ConfigError::new("threads", format!("could not start {threads} threads: {e}"))
            })?;

        let model = Model::try_new(&params)?;
        let mut ws = Workspace::new(n, &init.wall_positions, domain, h);
        ws.set_periodic(periodic);
        // Wall images within 2.5 × the support of a plane: the list radius (support plus a
        // skin of at most one support) and a quarter more for fluid a predictor half step
        // across the plane.
        ws.set_symmetry(symmetry, 2.5 * 2.0 * h);
        let mut sim = Self {
            model,
            domain,
            fluid: FluidState {
                pos: init.fluid_positions,
                vel,
                rho,
                mass,
                acc: vec![VectorOf::<N>::ZERO; n],
                drho: vec![0.0; n],
            },
            wall_pos: init.wall_positions,
            ws,
            time: 0.0,
            n_steps: 0,
            dt: 0.0,
            diverged: None,
            pool,
            stage_times: StageTimes::default(),
            slots: (0..n as u32).collect(),
            reorders: 0,
            rk4: Rk4::default(),
            images,
            open,
            labels,
            outflow: init.outflow,
            max_speed: init.max_speed,
        };
        sim.pool.install(|| {
            // Evaluate the right-hand side at the initial state: fixes the first Δt and makes
            // wall pressure and derivatives consistent with the state from the start.
            let (model, ws) = (&sim.model, &mut sim.ws);
            let s = StateRef {
                pos: &sim.fluid.pos,
                vel: &sim.fluid.vel,
                rho: &sim.fluid.rho,
                mass: &sim.fluid.mass,
            };
            forces::evaluate(
                model,
                s,
                ws,
                &mut sim.fluid.drho,
                &mut sim.fluid.acc,
                &mut StageTimes::default(),
            );
        });
        sim.dt = sim.compute_dt();
        Ok(sim)
    }

    /// The next step's `Δt`; records the largest speed.
    fn compute_dt(&mut self) -> Real {
        let p = &self.model.params;
        let (vmax, amax) = self.pool.install(|| {
            (
                timestep::max_norm(&self.fluid.vel),
                timestep::max_norm(&self.fluid.acc),
            )
        });
        // NaN (a diverged state) does not replace the record
        if vmax > self.max_speed {
            self.max_speed = vmax;
        }
        let dt = timestep::cfl_timestep(
            self.model.h,
            p.c0,
            p.acoustic_cfl(),
            p.force_cfl(),
            vmax,
            amax,
        );

        match p.viscosity {
            Viscosity::Artificial => dt,
            Viscosity::Laminar => dt.min(timestep::viscous_limit(self.model.h, p.rho0, p.mu)),
        }
    }

    /// Advances one step. On divergence the state is left as it was when detected.
    pub fn step(&mut self) -> Result<(), Diverged> {
        if let Some(d) = &self.diverged {
            return Err(d.clone());
        }
        let every = self.model.params.reorder_every;
        if every > 0 && self.n_steps > 0 && self.n_steps.is_multiple_of(every) {
            let t0 = Instant::now();
            self.reorder_by_cell();
            self.stage_times.neighbors += t0.elapsed().as_secs_f64();
        }
        let dt = self.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return self.fail(usize::MAX, DivergenceKind::NonFinite { field: "time step" });
        }
        // The integrator is chosen once per step (crate::integrator).
        match self.model.params.integrator {
            Integrator::PredictorCorrector => self.advance_with(&PredictorCorrector, dt),
            Integrator::Rk4 => {
                // The RK4 stage sums live in `self.rk4`; moved out while the stepper borrows
                // the state.
                let rk4 = std::mem::take(&mut self.rk4);
                self.advance_with(&rk4, dt);
                self.rk4 = rk4;
            }
        }
        self.time += dt;
        self.n_steps += 1;
        let t0 = Instant::now();
        if self.images.is_some() {
            let im = self.images;
            let (pos, vel) = (&mut self.fluid.pos, &mut self.fluid.vel);
            self.pool.install(|| {
                pos.par_iter_mut()
                    .zip(vel.par_iter_mut())
                    .for_each(|(q, u)| im.after_step(q, u))
            });
        }
        if self.open.any() {
            self.remove_outflow();
        }
        let failed = self.check_state();
        self.stage_times.integration += t0.elapsed().as_secs_f64();
        if let Some((i, kind)) = failed {
            return self.fail(i, kind);
        }
        match self.model.params.integrator {
            Integrator::PredictorCorrector => self.close_with(&PredictorCorrector),
            Integrator::Rk4 => {
                let rk4 = std::mem::take(&mut self.rk4);
                self.close_with(&rk4);
                self.rk4 = rk4;
            }
        }
        let t0 = Instant::now();
        self.dt = self.compute_dt();
        let (acc, slots) = (&self.fluid.acc, &self.slots);
        let non_finite = self.pool.install(|| {
            (0..slots.len())
                .into_par_iter()
                .find_first(|&id| !acc[slots[id] as usize].is_finite())
        });
        if let Some(i) = non_finite {
            return self.fail(
                i,
                DivergenceKind::NonFinite {
                    field: "acceleration",
                },
            );
        }
        self.stage_times.integration += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The integrator's view of the state (storage order).
    fn stepper(&mut self) -> (Stepper<'_, N>, &rayon::ThreadPool) {
        (
            Stepper {
                pos: &mut self.fluid.pos,
                vel: &mut self.fluid.vel,
                rho: &mut self.fluid.rho,
                mass: &self.fluid.mass,
                acc: &mut self.fluid.acc,
                drho: &mut self.fluid.drho,
                model: &self.model,
                ws: &mut self.ws,
                times: &mut self.stage_times,
            },
            &self.pool,
        )
    }

    /// [`TimeIntegrator::advance`] and [`TimeIntegrator::post_step`] of `integrator`.
    fn advance_with<I: TimeIntegrator<N> + Sync>(&mut self, integrator: &I, dt: Real) {
        let (mut s, pool) = self.stepper();
        pool.install(|| integrator::step_with(integrator, dt, &mut s));
    }

    /// [`TimeIntegrator::close`] of `integrator`.
    fn close_with<I: TimeIntegrator<N> + Sync>(&mut self, integrator: &I) {
        let (mut s, pool) = self.stepper();
        pool.install(|| integrator.close(&mut s));
    }

    /// Reorders fluid storage by cell (a stable counting sort on cells of side 2h), so that
    /// particles close in space are close in memory. Results do not change: neighbour sums run
    /// in particle-id order ([`crate::forces`]), and every output is returned in id order.
    pub fn reorder_by_cell(&mut self) {
        let (ws, pos) = (&mut self.ws, &self.fluid.pos);
        let perm = self.pool.install(|| ws.cell_order(pos)).to_vec();
        let perm = &perm[..];
        // Every registered per-particle field (crate::state).
        self.fluid.permute(perm);
        self.ws.permute_ids(perm);
        for (slot, &id) in self.ws.ids().iter().enumerate() {
            self.slots[id as usize] = slot as u32;
        }
        self.reorders += 1;
    }

    /// Number of storage reorderings so far.
    pub fn reorders(&self) -> u64 {
        self.reorders
    }

    /// `v` (in storage order) returned in particle-id order.
    fn in_id_order<T: Copy>(&self, v: &[T]) -> Vec<T> {
        self.slots.iter().map(|&s| v[s as usize]).collect()
    }

    /// Removes every fluid particle past an open face (see [`crate::outflow`]): adds it to
    /// the ledger (serially, in id order), drops it from every registered field, compacts
    /// the ids (the remaining particles keep their order) and resizes the workspace. A
    /// particle with a non-finite position, velocity or density is left for the checks.
    fn remove_outflow(&mut self) {
        let (open, d, slots, f) = (self.open, self.domain, &self.slots, &self.fluid);
        let n = slots.len();
        let leaving: Vec<bool> = self.pool.install(|| {
            (0..n)
                .into_par_iter()
                .map(|id| {
                    let k = slots[id] as usize;
                    let (p, v, r) = (f.pos[k], f.vel[k], f.rho[k]);
                    p.is_finite() && v.is_finite() && r.is_finite() && open.crossed(&d, p)
                })
                .collect()
        });
        if !leaving.contains(&true) {
            return;
        }
        let (g, rho0, c0) = (
            self.model.gravity,
            self.model.params.rho0,
            self.model.params.c0,
        );
        let mut new_id = vec![u32::MAX; n];
        let mut kept = 0u32;
        for id in 0..n {
            if leaving[id] {
                let k = slots[id] as usize;
                self.outflow
                    .add(f.mass[k], f.pos[k], f.vel[k], f.rho[k], g, rho0, c0);
            } else {
                new_id[id] = kept;
                kept += 1;
            }
        }
        let storage_ids: Vec<u32> = self
            .ws
            .ids()
            .iter()
            .filter(|&&id| !leaving[id as usize])
            .map(|&id| new_id[id as usize])
            .collect();
        let keep: Vec<bool> = self
            .ws
            .ids()
            .iter()
            .map(|&id| !leaving[id as usize])
            .collect();
        self.fluid.retain(&keep);
        let mut id = 0;
        self.labels.retain(|_| {
            id += 1;
            !leaving[id - 1]
        });
        self.slots = vec![0; kept as usize];
        for (slot, &id) in storage_ids.iter().enumerate() {
            self.slots[id as usize] = slot as u32;
        }
        self.ws.set_fluid(&storage_ids);
    }

    fn fail(&mut self, particle: usize, kind: DivergenceKind) -> Result<(), Diverged> {
        // The particle's original id (its label); usize::MAX (no particle) stays.
        let particle = self.labels.get(particle).map_or(particle, |&l| l as usize);
        let d = Diverged {
            step: self.n_steps,
            time: self.time,
            particle,
            kind,
        };
        self.diverged = Some(d.clone());
        Err(d)
    }

    /// First fluid particle (in id order) that violates a divergence criterion; returns its id.
    /// The first particle (in id order) whose state is non-finite, outside the density band or
    /// outside the domain. Parallel, and deterministic: `find_map_first` returns the
    /// lowest id that fails, whatever the thread count.
    fn check_state(&self) -> Option<(usize, DivergenceKind)> {
        let (lo, hi) = self.model.params.density_band;
        let d = self.domain;
        let check = |i: usize| {
            let slot = self.slots[i] as usize;
            let (p, v, r) = (
                self.fluid.pos[slot],
                self.fluid.vel[slot],
                self.fluid.rho[slot],
            );
            if !p.is_finite() {
                return Some((i, DivergenceKind::NonFinite { field: "position" }));
            }
            if !v.is_finite() {
                return Some((i, DivergenceKind::NonFinite { field: "velocity" }));
            }
            if !r.is_finite() {
                return Some((i, DivergenceKind::NonFinite { field: "density" }));
            }
            let ratio = r / self.model.params.rho0;
            if !(ratio >= lo && ratio <= hi) {
                return Some((
                    i,
                    DivergenceKind::DensityRatio {
                        ratio,
                        band: (lo, hi),
                    },
                ));
            }
            if d.is_outside(p) {
                return Some((
                    i,
                    DivergenceKind::LeftDomain {
                        position: (0..N).map(|a| p[a]).collect(),
                        lo: (0..N).map(|a| d.lo[a]).collect(),
                        hi: (0..N).map(|a| d.hi[a]).collect(),
                    },
                ));
            }
            None
        };
        self.pool.install(|| {
            (0..self.fluid.pos.len())
                .into_par_iter()
                .find_map_first(check)
        })
    }

    /// Advances `n` steps.
    pub fn step_n(&mut self, n: u64) -> Result<(), Diverged> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Steps while `time < t_end` (the last step may pass `t_end` by less than one `Δt`: the
    /// step sequence never depends on where a run is paused or written out). Returns early,
    /// with `Ok(false)`, once `budget` of wall time has passed; `Ok(true)` when `t_end` is
    /// reached.
    pub fn run_until(&mut self, t_end: Real, budget: Option<Duration>) -> Result<bool, Diverged> {
        let start = Instant::now();
        while self.time < t_end {
            self.step()?;
            if let Some(b) = budget {
                if start.elapsed() >= b && self.time < t_end {
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }

    /// SPH interpolation at `points`: `(u, p)` Shepard-normalised over fluid neighbours,
    /// `u(x) = Σ_j u_j W V_j / Σ_j W V_j` (same for `p`; with symmetry planes the mirror
    /// images of the fluid count as neighbours, and a point beyond a plane reads the flow at its
    /// mirror point, `u(x) = M u(M x)`); NaN where no fluid particle lies within `2h`.
    /// The formula lives in [`crate::probe::interpolate`], which probing a saved snapshot
    /// calls too.
    pub fn probe(&self, points: &[VectorOf<N>]) -> Vec<(VectorOf<N>, Real)> {
        // The probes interpolate with the solver's own kernel.
        let support = 2.0 * self.model.h;
        let mut cells = CellList::with_bounds(self.domain.lo, self.domain.hi, support);
        // With symmetry planes the mirror images of the fluid near them count too (ids after
        // every particle's, as in the neighbour sums), so a probe on or near a plane reads
        // what it reads in the full-domain flow.
        let f = &self.fluid;
        let mut ext = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        if self.images.symmetry.is_some() {
            let mut ghosts = Vec::new();
            let n = f.pos.len() as u32;
            self.images
                .ghosts(&f.pos, self.ws.ids(), support, n, false, &mut ghosts);
            ext.0 = f.pos.clone();
            ext.1 = f.vel.clone();
            ext.2 = f.rho.clone();
            ext.3 = f.mass.clone();
            ext.4 = self.ws.ids().to_vec();
            for g in &ghosts {
                let k = g.src as usize;
                ext.0.push(VectorOf::<N>::from_fn(|a| {
                    f.pos[k][a] * g.flip[a] + g.shift[a]
                }));
                ext.1
                    .push(VectorOf::<N>::from_fn(|a| f.vel[k][a] * g.flip[a]));
                ext.2.push(f.rho[k]);
                ext.3.push(f.mass[k]);
                ext.4.push(g.key);
            }
        }
        let state = if ext.0.is_empty() {
            crate::probe::ProbeState {
                pos: &f.pos,
                vel: &f.vel,
                rho: &f.rho,
                mass: &f.mass,
                ids: self.ws.ids(),
                periodic: self.images.periodic,
            }
        } else {
            crate::probe::ProbeState {
                pos: &ext.0,
                vel: &ext.1,
                rho: &ext.2,
                mass: &ext.3,
                ids: &ext.4,
                periodic: self.images.periodic,
            }
        };
        self.pool.install(|| cells.build(state.pos));
        // A point beyond a plane reads the flow at its mirror point, its velocity mirrored
        // back: `u(x) = M u(M x)`.
        let (mapped, flips): (Vec<VectorOf<N>>, Vec<VectorOf<N>>) = points
            .iter()
            .map(|&x| {
                let (mut q, mut f) = (x, VectorOf::<N>::splat(1.0));
                if let Some(s) = self.images.symmetry {
                    s.reflect(&mut q, &mut f);
                }
                (q, f)
            })
            .unzip();
        let (h, eos) = (self.model.h, self.model.eos);
        let out = match self.model.params.kernel {
            KernelKind::WendlandC2 => crate::probe::interpolate(
                &<WendlandC2<Dims<N>> as Kernel<Dims<N>>>::new(h),
                eos,
                state,
                &cells,
                &mapped,
            ),
            KernelKind::WendlandC4 => crate::probe::interpolate(
                &<WendlandC4<Dims<N>> as Kernel<Dims<N>>>::new(h),
                eos,
                state,
                &cells,
                &mapped,
            ),
        };
        out.into_iter()
            .zip(flips)
            .map(|((u, p), f)| (VectorOf::<N>::from_fn(|a| u[a] * f[a]), p))
            .collect()
    }

    /// Free-surface flag, outward normal and `λ` of every fluid particle at the current state,
    /// in particle-id order ([`crate::free_surface`]). Re-packs the current state first (so
    /// it is right after [`Simulation::reorder_by_cell`] too); the state does not change.
    pub fn free_surface(&mut self) -> Vec<SurfacePoint<N>> {
        let n = self.fluid.pos.len();
        let mut out = vec![SurfacePoint::<N>::default(); n];
        let (model, ws) = (&self.model, &mut self.ws);
        let s = StateRef {
            pos: &self.fluid.pos,
            vel: &self.fluid.vel,
            rho: &self.fluid.rho,
            mass: &self.fluid.mass,
        };
        fn run<const N: usize, K: Kernel<Dims<N>>>(
            k: &K,
            ws: &Workspace<N>,
            out: &mut [SurfacePoint<N>],
        ) where
            Dims<N>: Dim,
        {
            free_surface::detect(k, &ws.packed, ws.fluid_neighbors(), ws.n_fluidlike(), out);
        }
        self.pool.install(|| {
            ws.pack(s);
            ws.update_neighbors(model.support(), model.skin);
            match model.params.kernel {
                KernelKind::WendlandC2 => run(
                    &<WendlandC2<Dims<N>> as Kernel<Dims<N>>>::new(model.h),
                    ws,
                    &mut out,
                ),
                KernelKind::WendlandC4 => run(
                    &<WendlandC4<Dims<N>> as Kernel<Dims<N>>>::new(model.h),
                    ws,
                    &mut out,
                ),
            }
        });
        self.in_id_order(&out)
    }

    /// (kinetic, potential, compressible) energies [J per metre depth in 2D, J in 3D].
    pub fn energies(&self) -> (Real, Real, Real) {
        energy::energies(
            &self.in_id_order(&self.fluid.pos),
            &self.in_id_order(&self.fluid.vel),
            &self.in_id_order(&self.fluid.rho),
            &self.in_id_order(&self.fluid.mass),
            self.model.gravity,
            self.model.params.rho0,
            self.model.params.c0,
        )
    }

    /// What left through the open faces so far ([`crate::outflow`]).
    pub fn outflow(&self) -> Outflow<N> {
        self.outflow
    }

    /// Original id of every fluid particle still in the simulation, in id order (strictly
    /// increasing; `0..N` until a particle has left through an open face).
    pub fn particle_ids(&self) -> &[u64] {
        &self.labels
    }

    /// The largest speed `max_i |u_i|` at the end of any step so far (the initial state
    /// included) [m/s].
    pub fn max_speed(&self) -> Real {
        self.max_speed
    }

    /// [`Simulation::max_speed`] over `c0`: the largest Mach number of the run so far.
    pub fn max_mach(&self) -> Real {
        self.max_speed / self.model.params.c0
    }

    /// Number of fluid particles in the simulation now.
    pub fn n_fluid(&self) -> usize {
        self.slots.len()
    }

    /// Sets the clock after a restart: the state came in through [`Simulation::new`], whose
    /// evaluation at that state is what the interrupted run held, so stepping on is bitwise
    /// identical to never having stopped.
    pub fn set_clock(&mut self, time: Real, n_steps: u64) {
        self.time = time;
        self.n_steps = n_steps;
    }

    /// Changes the neighbour-list skin (a fraction of 2h); results are unaffected, speed is.
    pub fn with_neighbor_skin(mut self, skin: Real) -> Self {
        self.model.params.neighbor_skin = skin;
        self.model.skin = skin * self.model.support();
        self
    }

    /// Picks the neighbour loop (default: [`Isa::detect_for`] the arithmetic of
    /// `multiply_add`, AVX2 where the CPU has it). Speed only: every loop gives bitwise the
    /// same results. Refuses a loop the CPU cannot run (with `multiply_add = "fused"` the
    /// vector loops need FMA too).
    pub fn set_isa(&mut self, isa: Isa) -> Result<(), ConfigError> {
        let fused = self.model.params.multiply_add == crate::params::MultiplyAdd::Fused;
        if !isa.available_for(fused) {
            let have: Vec<&str> = Isa::ALL
                .into_iter()
                .filter(|i| i.available_for(fused))
                .map(Isa::name)
                .collect();
            let with = if fused {
                " with multiply_add = 'fused'"
            } else {
                ""
            };
            return Err(ConfigError::new(
                "simd",
                format!(
                    "got '{}'; this CPU runs {}{with}",
                    isa.name(),
                    have.join(", ")
                ),
            ));
        }
        self.model.isa = isa;
        Ok(())
    }

    /// The neighbour loop in use.
    pub fn isa(&self) -> Isa {
        self.model.isa
    }

    /// Parameters in use.
    pub fn params(&self) -> &Params {
        &self.model.params
    }
    /// The periodic axes in use (None: none).
    pub fn periodic(&self) -> Option<Periodic<N>> {
        self.images.periodic
    }
    /// The symmetry planes in use (None: none).
    pub fn symmetry(&self) -> Option<Symmetry<N>> {
        self.images.symmetry
    }
    /// The domain in use (`to_vec()`: `[xmin, ymin, xmax, ymax]` in 2D,
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]` in 3D).
    pub fn domain(&self) -> Bounds<Dims<N>> {
        self.domain
    }
    /// Gravity in use.
    pub fn gravity(&self) -> VectorOf<N> {
        self.model.gravity
    }
    /// Simulated time [s].
    pub fn time(&self) -> Real {
        self.time
    }
    /// Completed steps.
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }
    /// Time step the next step will take [s].
    pub fn dt(&self) -> Real {
        self.dt
    }
    /// Smoothing length [m].
    pub fn h(&self) -> Real {
        self.model.h
    }
    /// Every registered per-particle field ([`crate::state`]) in particle-id order.
    pub fn fluid_state(&self) -> FluidState<N> {
        self.fluid.in_id_order(&self.slots)
    }
    /// The registered field whose Python name ([`crate::state::FieldInfo::python`]) is
    /// `python_name`, in particle-id order (None: no such field).
    pub fn field(&self, python_name: &str) -> Option<FieldValues<N>> {
        let info = FluidState::<N>::INFO
            .iter()
            .find(|f| f.python == python_name)?;
        Some(self.fluid.column(info.name)?.gathered(&self.slots))
    }
    /// The exact state as a restart reads it back: every `restart` field of the registry
    /// ([`crate::state`]) in particle-id order, and the walls. `Simulation::new` of it, then
    /// [`Simulation::set_clock`], steps on bitwise as this simulation does.
    pub fn restart_state(&self) -> InitialState<N> {
        InitialState {
            fluid_ids: self.labels.clone(),
            outflow: self.outflow,
            max_speed: self.max_speed,
            ..self.fluid_state().restart_state(self.wall_pos.clone())
        }
    }
    /// Fluid pressures from the EOS.
    pub fn pressures(&self) -> Vec<Real> {
        self.densities()
            .iter()
            .map(|&r| self.model.eos.pressure(r))
            .collect()
    }
    /// Wall positions.
    pub fn wall_positions(&self) -> &[VectorOf<N>] {
        &self.wall_pos
    }
    /// Wall pressure at the current state (Adami).
    pub fn wall_pressure(&self) -> &[Real] {
        &self.ws.wall_pressure
    }
    /// Whether each fluid particle used the inverse `L_i` (false: identity fallback).
    pub fn renormalised(&self) -> Vec<bool> {
        self.in_id_order(&self.ws.l_inverted)
    }
    /// The divergence that stopped the run, if any.
    pub fn divergence(&self) -> Option<&Diverged> {
        self.diverged.as_ref()
    }
    /// (rebuilds, reuses) of the neighbour lists so far.
    pub fn neighbor_list_stats(&self) -> (u64, u64) {
        (self.ws.rebuilds, self.ws.reuses)
    }
    /// Accumulated stage timings.
    pub fn stage_times(&self) -> StageTimes {
        self.stage_times
    }
    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// Approximate heap bytes held by the simulation.
    pub fn heap_bytes(&self) -> usize {
        self.fluid.heap_bytes()
            + self.wall_pos.capacity() * std::mem::size_of::<VectorOf<N>>()
            + self.slots.capacity() * 4
            + self.rk4.heap_bytes()
            + self.ws.heap_bytes()
    }
}

/// The id-order getters, one per registered field ([`crate::state`]): `positions`,
/// `velocities`, `densities`, `masses`, `accelerations`, `density_rates`.
macro_rules! id_order_getters {
    ($( $(#[$doc:meta])* $name:ident: $kind:ident, $getter:ident, $py:literal, $unit:literal,
        $role:ident $($init:ident)?; )*) => {
        impl<const N: usize> Simulation<N>
        where
            Dims<N>: Dim,
        {
            $(
                $(#[$doc])*
                ///
                /// In particle-id order (a copy).
                pub fn $getter(&self) -> Vec<crate::state::field_ty!($kind)> {
                    self.in_id_order(&self.fluid.$name)
                }
            )*
        }
    };
}
crate::state::fluid_field_table!(id_order_getters);
