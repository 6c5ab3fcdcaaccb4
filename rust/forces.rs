//! One evaluation of the right-hand side `(Dρ/Dt, Du/Dt)` at a given fluid state.
//!
//! Three neighbour passes, each a per-particle gather (`par_iter_mut`, every particle writes
//! only its own slot, neighbours in a canonical order), so the result is bitwise independent
//! of the number of threads:
//!
//! 1. walls: Adami extrapolation `p_w`, `ρ_w`, `ũ_w` from fluid neighbours
//!    ([`crate::boundary::adami`]);
//! 2. fluid: renormalisation matrix `A_i` and renormalised density gradient `⟨∇ρ⟩ᴸ_i`
//!    ([`crate::physics::renormalisation`]), fluid and wall neighbours;
//! 3. fluid: continuity with the δ-term and momentum with pressure, gravity, artificial
//!    viscosity and damping ([`crate::physics`]).
//!
//! Generic over the dimension `N` (`Dims<N>`, [`crate::dim`]): one implementation, compiled
//! for 2D and 3D. What differs by dimension is in the types (vectors, matrices, the number of
//! sums of the gradient pass, `V_w = dx^N`), never in the passes.
//!
//! Data layout: everything a neighbour contributes (position, velocity, density, volume,
//! density gradient) sits in one [`Packed`] record (64 bytes, one cache line, in 2D; 128 bytes
//! in 3D), so a neighbour costs one record load; walls follow the fluid in the same array with
//! `u = ũ_w`, `ρ = ρ_w`, `V = dx^N`.
//! Pressure is recomputed from density (`p = c0² (ρ − ρ0)`, one multiply–add) instead of being
//! stored. Neighbour lists ([`crate::neighbors::NeighborLists`]) are Verlet lists with a skin,
//! sorted by particle id: fluid neighbours come first, walls (keys ≥ N) last. The sums of passes
//! 2 and 3 run in [`crate::lanes`] (AVX2 or scalar, bitwise the same) over the pair terms
//! defined here ([`GradientTerms`], [`FluidForceTerms`], [`WallForceTerms`]), which call the
//! generic pair functions of [`crate::physics`].

use crate::boundary::adami::{Extrapolation, WallSlip};
use crate::dim::{Bounds, Dim, Dims, FixedArray, Matrix, Vector, VectorOf};
use crate::error::ConfigError;
use crate::kernel::{Kernel, WendlandC2, WendlandC4};
pub use crate::lanes::Packed;
use crate::lanes::{self, within_support, Isa, Neighbour, PairGeometry, PairTerms};
use crate::math::Real;
use crate::neighbors::{CellList, NeighborLists};
use crate::params::{
    DensityDiffusion, KernelKind, MultiplyAdd, Params, Shifting, Viscosity, WallModel,
};
use crate::periodic::{Ghost, Images, Periodic, Symmetry};
use crate::physics::damping::{self, DampingZone};
use crate::physics::density_diffusion::{
    self, Antuono, DiffusionTerm, MolteniColagrossi, NoDiffusion,
};
use crate::physics::equation_of_state::LinearEos;
use crate::physics::viscosity::{Artificial, Inviscid, Laminar, ViscousTerm};
use crate::physics::{continuity, momentum, renormalisation};
use crate::simd::{Fused, LVec, Lane, MulAdd, Separate};
use rayon::prelude::*;
use std::marker::PhantomData;
use std::time::Instant;

/// What the passes need: the solver parameters ([`Params`], declared once in
/// [`crate::params`]) and what is derived from them once ([`Model::new`]), in dimension `N`.
#[derive(Debug, Clone)]
pub struct Model<const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// Smoothing length `h = h_factor · dx` [m].
    pub h: Real,
    /// Equation of state (holds `c0`, `ρ0`).
    pub eos: LinearEos,
    /// Verlet skin added to the support for the neighbour lists [m] (`neighbor_skin · 2h`;
    /// 0: rebuild every evaluation).
    pub skin: Real,
    /// The parameters: kernel, density diffusion, viscosity, wall model and their
    /// coefficients are read from here.
    pub params: Params,
    /// The neighbour loop the passes run ([`Isa::detect_for`] the arithmetic of
    /// `multiply_add`, unless a caller picks another one, e.g. a benchmark; results are
    /// bitwise the same for every choice).
    pub isa: Isa,
    /// Gravity `g` in this dimension ([`Params::gravity_of`]).
    pub gravity: VectorOf<N>,
    /// The damping zones in this dimension ([`Params::damping_of`]).
    pub damping: Vec<DampingZone<N>>,
}

impl<const N: usize> Model<N>
where
    Dims<N>: Dim,
{
    /// The model of `p` (which must have passed [`Params::validate`]), or the refusal of a
    /// parameter whose size does not fit dimension `N` (gravity, damping zones).
    pub fn try_new(p: &Params) -> Result<Self, ConfigError> {
        let h = p.h();
        Ok(Self {
            h,
            eos: LinearEos {
                c0: p.c0,
                rho0: p.rho0,
            },
            skin: p.neighbor_skin * 2.0 * h,
            params: p.clone(),
            isa: Isa::detect_for(p.multiply_add == MultiplyAdd::Fused),
            gravity: p.gravity_of::<N>()?,
            damping: p.damping_of::<N>()?,
        })
    }

    /// [`Model::try_new`] for parameters known to fit dimension `N` (panics otherwise:
    /// [`crate::Simulation::new`] checks them first).
    pub fn new(p: &Params) -> Self {
        Self::try_new(p).unwrap_or_else(|e| panic!("parameters do not fit {N}D: {e}"))
    }

    /// Support radius `2h` (every kernel of [`KernelKind`] has it).
    pub fn support(&self) -> Real {
        2.0 * self.h
    }
}

/// A fluid state to evaluate, as separate arrays (used to fill [`Packed`]).
#[derive(Clone, Copy)]
pub struct StateRef<'a, const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// Positions.
    pub pos: &'a [VectorOf<N>],
    /// Velocities.
    pub vel: &'a [VectorOf<N>],
    /// Densities.
    pub rho: &'a [Real],
    /// Masses.
    pub mass: &'a [Real],
}

/// Wall-clock timings of the step stages, accumulated [s].
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// Cell list and neighbour lists (including the skin check).
    pub neighbors: f64,
    /// Adami wall pass.
    pub walls: f64,
    /// `L` matrix and density gradient.
    pub gradient: f64,
    /// Continuity, δ-term, momentum.
    pub forces: f64,
    /// Predictor, corrector, packing, time step and checks.
    pub integration: f64,
}

/// Buffers reused across evaluations (no allocation after the first few steps).
#[derive(Debug, Clone)]
pub struct Workspace<const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// Fluid records followed by wall records.
    pub packed: Vec<Packed<N>>,
    /// Number of fluid particles at the head of `packed`.
    pub n_fluid: usize,
    /// Number of ghost records after the fluid (periodic and mirror images; 0 without image
    /// boundaries): `packed` is `[fluid | ghosts | walls | wall images]` ([`crate::periodic`]).
    pub n_ghost: usize,
    /// Number of wall particles (the wall records after the fluid ghosts; their mirror images
    /// follow them).
    pub n_wall: usize,
    images: Images<N>,
    ghosts: Vec<Ghost<N>>,
    /// Mirror images of the walls (fixed: walls do not move), `src` the wall index.
    wall_ghosts: Vec<Ghost<N>>,
    /// Adami wall pressure.
    pub wall_pressure: Vec<Real>,
    /// Whether `L_i` was the inverse (true) or the identity fallback.
    pub l_inverted: Vec<bool>,
    cells: CellList<Dims<N>>,
    cells_bounds: Bounds<Dims<N>>,
    fluid_neighbors: NeighborLists,
    wall_neighbors: NeighborLists,
    /// Positions of fluid and walls at the last list build (the cell list sorts these).
    list_pos: Vec<VectorOf<N>>,
    /// Canonical order of neighbours: fluid slot `j` sorts by its particle id, wall `w` by
    /// `N + w` (so walls come last).
    sort_key: Vec<u32>,
    built_radius: Real,
    /// Number of list rebuilds (diagnostics).
    pub rebuilds: u64,
    /// Number of list reuses (diagnostics).
    pub reuses: u64,
    /// The particle shift the step's last stage evaluation summed, for the step's `post_step`
    /// ([`crate::shifting`]; empty unless `shifting` is on).
    pub(crate) shift: crate::shifting::Pending<N>,
}

impl<const N: usize> Workspace<N>
where
    Dims<N>: Dim,
{
    /// Buffers for `n_fluid` fluid and the given walls, with a grid over `domain`.
    pub fn new(
        n_fluid: usize,
        walls: &[VectorOf<N>],
        domain: impl Into<Bounds<Dims<N>>>,
        h: Real,
    ) -> Self {
        let domain: Bounds<Dims<N>> = domain.into();
        let m = walls.len();
        let mut packed = vec![Packed::default(); n_fluid + m];
        for (w, p) in walls.iter().enumerate() {
            packed[n_fluid + w].pos = *p;
        }
        Self {
            packed,
            n_fluid,
            n_ghost: 0,
            n_wall: m,
            images: Images::default(),
            ghosts: Vec::new(),
            wall_ghosts: Vec::new(),
            wall_pressure: vec![0.0; m],
            l_inverted: vec![false; n_fluid],
            cells: CellList::with_bounds(domain.lo, domain.hi, 2.0 * h),
            cells_bounds: domain,
            fluid_neighbors: NeighborLists::default(),
            wall_neighbors: NeighborLists::default(),
            list_pos: Vec::new(),
            sort_key: (0..(n_fluid + m) as u32).collect(),
            built_radius: 0.0,
            rebuilds: 0,
            reuses: 0,
            shift: Default::default(),
        }
    }

    /// Makes the axes of `p` periodic (ghost images of the fluid near their sides) and
    /// invalidates the neighbour lists.
    pub fn set_periodic(&mut self, p: Option<Periodic<N>>) {
        self.images.periodic = p;
        self.built_radius = 0.0;
    }

    /// Sets the symmetry planes (mirror images of the fluid and the walls near them) and
    /// invalidates the neighbour lists. The wall images (walls within the support plus the
    /// skin, `neighbor_skin ≤ 1`, of a plane: `reach`) are made here, once.
    pub fn set_symmetry(&mut self, s: Option<Symmetry<N>>, reach: Real) {
        self.images.symmetry = s;
        self.built_radius = 0.0;
        let n = self.n_fluid;
        let first_wall = n + self.n_ghost;
        let m = self.n_wall;
        let wall_pos: Vec<VectorOf<N>> = self.packed[first_wall..first_wall + m]
            .iter()
            .map(|r| r.pos)
            .collect();
        let ids: Vec<u32> = (0..m as u32).collect();
        let base = Periodic::<N>::KEYS_PER_PARTICLE * n as u32 + m as u32;
        let mut wg = Vec::new();
        self.images
            .ghosts(&wall_pos, &ids, reach, base, false, &mut wg);
        self.wall_ghosts = wg;
        self.packed.truncate(first_wall + m);
        let images: Vec<Packed<N>> = self
            .wall_ghosts
            .iter()
            .map(|g| g.map(&self.packed[first_wall + g.src as usize]))
            .collect();
        self.packed.extend(images);
        self.rewrite_keys();
    }

    /// The sort keys after the fluid ids: fluid ghosts, walls (from `3^N · N`), wall images.
    fn rewrite_keys(&mut self) {
        let n = self.n_fluid;
        self.sort_key.truncate(n);
        self.sort_key
            .extend(self.ghosts[..self.n_ghost].iter().map(|gh| gh.key));
        let wall_base = if self.images.is_some() {
            Periodic::<N>::KEYS_PER_PARTICLE * n as u32
        } else {
            n as u32
        };
        self.sort_key
            .extend((0..self.n_wall as u32).map(|w| wall_base + w));
        self.sort_key
            .extend(self.wall_ghosts.iter().map(|gh| gh.key));
    }

    /// Index of the first wall record (after the fluid and its ghosts).
    #[inline]
    fn first_wall(&self) -> usize {
        self.n_fluid + self.n_ghost
    }
    /// Fluid and ghost records: the neighbours that count as fluid (`packed[..n_fluidlike]`).
    #[inline]
    pub fn n_fluidlike(&self) -> usize {
        self.n_fluid + self.n_ghost
    }

    /// Regenerates the ghost records from the fluid records (positions as they are now) with
    /// the given reach, rewrites their sort keys (walls after them) and moves the wall
    /// records behind them.
    fn regenerate_ghosts(&mut self, reach: Real) {
        if !self.images.is_some() {
            return;
        }
        let n = self.n_fluid;
        let fluid_pos: Vec<VectorOf<N>> = self.packed[..n].iter().map(|r| r.pos).collect();
        self.images.ghosts(
            &fluid_pos,
            &self.sort_key[..n],
            reach,
            n as u32,
            true,
            &mut self.ghosts,
        );
        // Move the wall records and their images (with what the wall pass left in them)
        // behind the new ghosts.
        let walls: Vec<Packed<N>> = self.packed.drain(n + self.n_ghost..).collect();
        let g = self.ghosts.len();
        self.n_ghost = g;
        self.packed.truncate(n);
        self.packed.resize(n + g, Packed::default());
        self.packed.extend(walls);
        self.rewrite_keys();
        self.refresh_ghosts();
    }

    /// Maps each fluid ghost's source record into the ghost record ([`Ghost::map`]).
    fn refresh_ghosts(&mut self) {
        let n = self.n_fluid;
        let (fluid, rest) = self.packed.split_at_mut(n);
        rest[..self.n_ghost]
            .par_iter_mut()
            .zip(self.ghosts.par_iter())
            .for_each(|(r, gh)| *r = gh.map(&fluid[gh.src as usize]));
    }

    /// Maps each wall image's source wall record (as the wall pass left it) into the image.
    fn refresh_wall_ghosts(&mut self) {
        if self.wall_ghosts.is_empty() {
            return;
        }
        let first = self.first_wall();
        let (walls, images) = self.packed[first..].split_at_mut(self.n_wall);
        images
            .par_iter_mut()
            .zip(self.wall_ghosts.par_iter())
            .for_each(|(r, gh)| *r = gh.map(&walls[gh.src as usize]));
    }

    /// Sets the particle id of every fluid slot (after a reordering) and invalidates the
    /// neighbour lists.
    pub fn set_ids(&mut self, ids: &[u32]) {
        self.sort_key[..self.n_fluid].copy_from_slice(ids);
        self.built_radius = 0.0;
    }

    /// Shrinks the fluid part to `ids.len()` records whose particle ids are `ids` (after the
    /// removal of particles that left through an open face, [`crate::outflow`]); the ghosts
    /// are regenerated and the neighbour lists rebuilt at the next evaluation.
    pub fn set_fluid(&mut self, ids: &[u32]) {
        let n = ids.len();
        // The walls and their mirror images move behind the new fluid part; the images' keys
        // follow the new fluid count (`3^N N + M + (3^N − 1) w + m`).
        let walls: Vec<Packed<N>> = self.packed.drain(self.n_fluid + self.n_ghost..).collect();
        let per = Periodic::<N>::KEYS_PER_PARTICLE;
        let (old_base, new_base) = (per * self.n_fluid as u32, per * n as u32);
        for g in &mut self.wall_ghosts {
            g.key = g.key - old_base + new_base;
        }
        self.packed.clear();
        self.packed.resize(n, Packed::default());
        self.packed.extend(walls);
        self.n_fluid = n;
        self.n_ghost = 0;
        self.ghosts.clear();
        self.sort_key.clear();
        self.sort_key.extend_from_slice(ids);
        self.rewrite_keys();
        self.l_inverted.resize(n, false);
        self.list_pos.clear();
        self.built_radius = 0.0;
    }

    /// Applies a storage permutation (slot `k` now holds what slot `perm[k]` held) to the
    /// particle ids and to the pending particle shift, and invalidates the neighbour lists.
    pub fn permute_ids(&mut self, perm: &[u32]) {
        let permuted: Vec<u32> = perm.iter().map(|&k| self.sort_key[k as usize]).collect();
        self.sort_key[..self.n_fluid].copy_from_slice(&permuted);
        self.shift.permute(perm);
        self.built_radius = 0.0;
    }

    /// The fluid ghost records' sources and maps (`packed[n_fluid + g]` is ghost `g`).
    pub fn ghosts(&self) -> &[Ghost<N>] {
        &self.ghosts[..self.n_ghost]
    }

    /// The wall images' source walls and maps (`packed[n_fluid + n_ghost + n_wall + g]` is
    /// image `g`).
    pub fn wall_ghosts(&self) -> &[Ghost<N>] {
        &self.wall_ghosts
    }

    /// The fluid particles' neighbour lists (indices into `packed`) of the last build.
    pub fn fluid_neighbors(&self) -> &NeighborLists {
        &self.fluid_neighbors
    }

    /// Particle id of each fluid storage slot.
    pub fn ids(&self) -> &[u32] {
        &self.sort_key[..self.n_fluid]
    }

    /// The permutation that sorts `pos` by cell (stable counting sort on the solver's grid).
    /// Uses the workspace's cell list, so the neighbour lists must be rebuilt afterwards
    /// ([`Workspace::set_ids`] does that).
    pub fn cell_order(&mut self, pos: &[VectorOf<N>]) -> &[u32] {
        self.cells.build(pos);
        self.built_radius = 0.0;
        self.cells.sorted_indices()
    }

    /// Fills the fluid records from `s` (position, velocity, density, volume).
    pub fn pack(&mut self, s: StateRef<'_, N>) {
        let n = self.n_fluid;
        self.packed[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| {
                r.pos = s.pos[i];
                r.vel = s.vel[i];
                r.rho = s.rho[i];
                r.vol = s.mass[i] / s.rho[i];
            });
    }

    /// Rebuilds the cell list and both neighbour lists when a particle may have crossed into
    /// the support since the last build.
    ///
    /// Lists hold every pair closer than `radius + skin` (Verlet lists). They stay valid while
    /// no fluid particle has moved more than `skin / 2` since the build (two particles closing
    /// in on each other then still cannot get closer than `radius` unlisted; walls are fixed).
    /// Each list is sorted by particle id and every pass skips pairs at `r ≥ radius`, so
    /// the sums run over exactly the pairs within the support in a canonical order: results do
    /// not depend on when the lists were last built — which keeps restarts bitwise exact.
    pub fn update_neighbors(&mut self, radius: Real, skin: Real) {
        let n = self.n_fluid;
        let list_radius = radius + skin;
        self.refresh_ghosts();
        if self.built_radius == list_radius && self.list_pos.len() == self.packed.len() {
            let max_disp2 = self.packed[..n]
                .par_iter()
                .zip(self.list_pos[..n].par_iter())
                .map(|(a, b)| (a.pos - *b).length_squared())
                .reduce(|| 0.0, Real::max);
            if 4.0 * max_disp2 < skin * skin {
                self.reuses += 1;
                return;
            }
        }
        self.rebuilds += 1;
        // Ghost reach: the list radius plus a quarter of it for positions a predictor half
        // step outside the period (see crate::periodic).
        self.regenerate_ghosts(1.25 * list_radius);
        let n_like = self.n_fluidlike();
        if self.cells.cell_size() < list_radius {
            let b = self.cells_bounds;
            self.cells = CellList::with_bounds(b.lo, b.hi, list_radius);
        }
        self.list_pos.clear();
        self.list_pos.extend(self.packed.iter().map(|p| p.pos));
        self.cells.build(&self.list_pos);
        let key = &self.sort_key;
        let pos = &self.list_pos;
        self.fluid_neighbors.rebuild_with(
            &self.cells,
            pos,
            n,
            |i| pos[i],
            list_radius,
            |i, j| j as usize != i,
            |j| key[j as usize],
        );
        let walls = &self.list_pos[n_like..n_like + self.n_wall];
        self.wall_neighbors.rebuild_with(
            &self.cells,
            pos,
            walls.len(),
            |w| walls[w],
            list_radius,
            |_, j| (j as usize) < n_like,
            |j| key[j as usize],
        );
        self.built_radius = list_radius;
    }

    /// Bytes held by the workspace (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.packed.capacity() * std::mem::size_of::<Packed<N>>()
            + self.list_pos.capacity() * std::mem::size_of::<VectorOf<N>>()
            + self.wall_pressure.capacity() * 8
            + self.l_inverted.capacity()
            + self.sort_key.capacity() * 4
            + (self.ghosts.capacity() + self.wall_ghosts.capacity())
                * std::mem::size_of::<Ghost<N>>()
            + self.cells.heap_bytes()
            + self.fluid_neighbors.heap_bytes()
            + self.wall_neighbors.heap_bytes()
            + self.shift.heap_bytes()
    }
}

/// Index in a sorted list where wall neighbours (indices ≥ `n`) begin.
#[inline]
fn split_at_walls(list: &[u32], n: usize) -> usize {
    list.partition_point(|&j| (j as usize) < n)
}

/// Pass 1: wall pressure, density and velocity from the current fluid records (the Adami
/// wall model, [`crate::boundary::adami`]). Wall volume `V_w = dx^N`.
pub fn wall_pass<const N: usize, K: Kernel<Dims<N>>>(k: &K, model: &Model<N>, ws: &mut Workspace<N>)
where
    Dims<N>: Dim,
{
    let n = ws.n_fluidlike();
    let g = model.gravity; // a_w = 0 for a fixed tank
    let support_sq = k.support_sq();
    let eos = model.eos;
    let v_wall = <Dims<N> as Dim>::times_h_pow(1.0, model.params.dx);
    let lists = &ws.wall_neighbors;
    let (fluid, walls) = ws.packed.split_at_mut(n);
    let fluid = &*fluid;
    walls[..ws.n_wall]
        .par_iter_mut()
        .zip(ws.wall_pressure.par_iter_mut())
        .enumerate()
        .for_each(|(w, (rec, p_w))| {
            let r_w = rec.pos;
            let mut acc = Extrapolation::<N>::default();
            for (nb, r_wf, r2) in within_support(fluid, lists.of(w), r_w, support_sq) {
                let wv = k.value(r2.sqrt());
                acc.add(wv, eos.pressure(nb.rho), nb.rho, nb.vel, r_wf, g);
            }
            let (p, u) = acc.finish(model.params.clamp_wall_pressure);
            *p_w = p;
            rec.vel = u;
            rec.rho = eos.density(p);
            rec.vol = v_wall;
        });
    ws.refresh_wall_ghosts();
}

/// The gradient pass's pair term: [`renormalisation::gradient_pair`] for particle `i`.
#[derive(Debug, Clone, Copy)]
pub struct GradientTerms {
    /// `ρ_i`.
    pub rho_i: Real,
}

impl<const N: usize> PairTerms<N> for GradientTerms
where
    Dims<N>: Dim,
{
    type Out<L: Lane> = <Dims<N> as Dim>::SymAndVector<L>;
    /// Products only: the same in either arithmetic.
    #[inline(always)]
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L> {
        let mut out = Self::Out::<L>::filled(L::splat(0.0));
        renormalisation::gradient_pair(g.r_ij, g.fv, nb.rho - L::splat(self.rho_i), out.as_mut());
        out
    }
}

/// Pass 2: renormalised density gradient of every fluid particle, written to `grad_out` and
/// then into the records (pair terms in the arithmetic `m`).
pub fn gradient_pass<M: MulAdd, const N: usize, K: Kernel<Dims<N>>>(
    k: &K,
    isa: Isa,
    m: M,
    ws: &mut Workspace<N>,
    grad_out: &mut [VectorOf<N>],
) where
    Dims<N>: Dim,
{
    let (packed, lists) = (&ws.packed, &ws.fluid_neighbors);
    grad_out
        .par_iter_mut()
        .zip(ws.l_inverted.par_iter_mut())
        .enumerate()
        .for_each(|(i, (grad, used))| {
            let me = &packed[i];
            // `A_i = −Σ ∇_i W_ij V_j ⊗ r_ij` is symmetric (∇_i W_ij ∥ r_ij): N(N+1)/2 sums
            // of products (3 in 2D, 6 in 3D), negated at the end (exact), see
            // [`renormalisation::gradient_pair`]. One loop for fluid and wall neighbours: the
            // record layout makes them alike.
            let t = GradientTerms { rho_i: me.rho };
            let s = lanes::sums(isa, m, k, packed, lists.of(i), me.pos, &t);
            let s = s.as_ref();
            let n_sym = s.len() - N;
            let mut sym = <Dims<N> as Dim>::Sym::default();
            for c in 0..n_sym {
                sym[c] = s[c];
            }
            let a = -<Dims<N> as Dim>::sym_to_matrix(sym);
            let (l, inverted) = renormalisation::correction_matrix(a);
            *grad = l.mul_vec(VectorOf::<N>::from_fn(|c| s[n_sym + c]));
            *used = inverted;
        });
    store_gradient(ws, grad_out);
}

/// The end of the gradient pass: `½⟨∇ρ⟩ᴸ` from `grad` into the fluid records and their
/// periodic images.
pub(crate) fn store_gradient<const N: usize>(ws: &mut Workspace<N>, grad: &[VectorOf<N>])
where
    Dims<N>: Dim,
{
    let n = ws.n_fluid;
    ws.packed[..n]
        .par_iter_mut()
        .zip(grad.par_iter())
        .for_each(|(r, g)| r.half_grad = *g * 0.5);
    ws.refresh_ghosts();
}

/// The force pass's fluid–fluid pair term for particle `i`: `[div, diff, force.x, force.y]`,
/// the sums `Σ u_ij·∇_i W_ij V_j` ([`continuity`]), `Σ ψ_ij F_ij V_j`
/// ([`density_diffusion`]) and `Σ` pressure + viscous force before `÷ ρ_i` ([`momentum`]).
#[derive(Debug, Clone, Copy)]
pub struct FluidForceTerms<Df, V, const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// `u_i`.
    pub u: VectorOf<N>,
    /// `ρ_i`.
    pub rho: Real,
    /// `p_i`.
    pub p: Real,
    /// `½⟨∇ρ⟩ᴸ_i`.
    pub half_grad: VectorOf<N>,
    /// Equation of state (`p_j` from `ρ_j`).
    pub eos: LinearEos,
    /// Viscous term.
    pub visc: V,
    /// Density-diffusion term.
    pub diffusion: PhantomData<Df>,
}

/// `[a, b, f_0, …, f_{N−1}]` as the force pass's sums.
#[inline(always)]
fn two_and_vector<L: Lane, const N: usize>(
    a: L,
    b: L,
    f: LVec<L, N>,
) -> <Dims<N> as Dim>::TwoAndVector<L>
where
    Dims<N>: Dim,
{
    let mut out = <Dims<N> as Dim>::TwoAndVector::<L>::filled(a);
    let o = out.as_mut();
    o[1] = b;
    o[2..].copy_from_slice(&f.0);
    out
}

impl<Df: DiffusionTerm, V: ViscousTerm, const N: usize> PairTerms<N> for FluidForceTerms<Df, V, N>
where
    Dims<N>: Dim,
{
    type Out<L: Lane> = <Dims<N> as Dim>::TwoAndVector<L>;
    #[inline(always)]
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L> {
        let gwv = g.r_ij * g.fv;
        let u_ij = LVec::splat_vector(self.u) - nb.vel;
        let div = continuity::divergence_pair::<M, L, N>(u_ij, gwv);
        let rho_i = L::splat(self.rho);
        let hg_i = LVec::splat_vector(self.half_grad);
        let diff = Df::pair_as::<M, L, N>(rho_i, nb.rho, hg_i, nb.half_grad, g.r_ij, g.fv);
        let p_j = self.eos.pressure(nb.rho);
        let f = momentum::pair_force::<M, L, N, V>(
            &self.visc,
            gwv,
            L::splat(self.p),
            p_j,
            u_ij,
            g.r_ij,
            g.r2,
            g.fv,
        );
        two_and_vector(div, diff, f)
    }
}

/// The force pass's fluid–wall pair term for particle `i`, same sums as
/// [`FluidForceTerms`]: the wall's velocity is zero in the continuity term (fixed tank), the
/// δ-term runs over fluid only (docs/method.md §2: its sum gets `+0`, which changes no bit),
/// the viscous term sees the wall's `ũ_w` (no-slip) or nothing ([`Inviscid`], free slip).
#[derive(Debug, Clone, Copy)]
pub struct WallForceTerms<V, const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// `u_i`.
    pub u: VectorOf<N>,
    /// `p_i`.
    pub p: Real,
    /// Equation of state (`p_w` from `ρ_w`).
    pub eos: LinearEos,
    /// Viscous term of wall pairs.
    pub visc: V,
}

impl<V: ViscousTerm, const N: usize> PairTerms<N> for WallForceTerms<V, N>
where
    Dims<N>: Dim,
{
    type Out<L: Lane> = <Dims<N> as Dim>::TwoAndVector<L>;
    #[inline(always)]
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L> {
        let gwv = g.r_ij * g.fv;
        let u_i = LVec::splat_vector(self.u);
        let div = continuity::divergence_pair::<M, L, N>(u_i, gwv);
        let p_w = self.eos.pressure(nb.rho);
        let f = momentum::pair_force::<M, L, N, V>(
            &self.visc,
            gwv,
            L::splat(self.p),
            p_w,
            u_i - nb.vel,
            g.r_ij,
            g.r2,
            g.fv,
        );
        two_and_vector(div, L::splat(0.0), f)
    }
}

/// Pass 3: `Dρ/Dt` and `Du/Dt` of every fluid particle (pair terms in the arithmetic `M`).
pub fn force_pass<M: MulAdd, const N: usize, K: Kernel<Dims<N>>>(
    k: &K,
    model: &Model<N>,
    ws: &Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
) where
    Dims<N>: Dim,
{
    let (h, c0, rho0) = (k.h(), model.eos.c0, model.eos.rho0);
    // The roles are chosen here, once per pass: the loops below are compiled per choice.
    match model.params.viscosity {
        Viscosity::Artificial => {
            let v = Artificial::new(model.params.alpha, h, c0, rho0);
            match model.params.wall_slip {
                WallSlip::FreeSlip => {
                    force_pass_diffusion::<M, N, K, _, _>(k, model, ws, drho, acc, v, Inviscid)
                }
                WallSlip::NoSlip => {
                    force_pass_diffusion::<M, N, K, _, _>(k, model, ws, drho, acc, v, v)
                }
            }
        }
        Viscosity::Laminar => {
            let v = Laminar::new(model.params.mu, h);
            match model.params.wall_slip {
                WallSlip::FreeSlip => {
                    force_pass_diffusion::<M, N, K, _, _>(k, model, ws, drho, acc, v, Inviscid)
                }
                WallSlip::NoSlip => {
                    force_pass_diffusion::<M, N, K, _, _>(k, model, ws, drho, acc, v, v)
                }
            }
        }
    }
}

/// [`force_pass`], density-diffusion dispatch.
fn force_pass_diffusion<
    M: MulAdd,
    const N: usize,
    K: Kernel<Dims<N>>,
    V: ViscousTerm,
    W: ViscousTerm,
>(
    k: &K,
    model: &Model<N>,
    ws: &Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    visc: V,
    wall_visc: W,
) where
    Dims<N>: Dim,
{
    match model.params.density_diffusion {
        DensityDiffusion::Antuono => {
            force_pass_with::<M, N, K, Antuono, V, W>(k, model, ws, drho, acc, visc, wall_visc)
        }
        DensityDiffusion::MolteniColagrossi => force_pass_with::<M, N, K, MolteniColagrossi, V, W>(
            k, model, ws, drho, acc, visc, wall_visc,
        ),
        DensityDiffusion::None => {
            force_pass_with::<M, N, K, NoDiffusion, V, W>(k, model, ws, drho, acc, visc, wall_visc)
        }
    }
}

/// [`force_pass`] for one density-diffusion term `Df`, fluid viscous term `visc` and wall
/// viscous term `wall_visc`.
fn force_pass_with<
    M: MulAdd,
    const N: usize,
    K: Kernel<Dims<N>>,
    Df: DiffusionTerm,
    V: ViscousTerm,
    W: ViscousTerm,
>(
    k: &K,
    model: &Model<N>,
    ws: &Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    visc: V,
    wall_visc: W,
) where
    Dims<N>: Dim,
{
    let n = ws.n_fluidlike();
    let h = k.h();
    let c0 = model.eos.c0;
    let eos = model.eos;
    let delta_coef = model.params.delta * h * c0;
    let zones = &model.damping[..];
    let gravity = model.gravity;
    let packed = &ws.packed;
    let isa = model.isa;
    drho.par_iter_mut()
        .zip(acc.par_iter_mut())
        .enumerate()
        .for_each(|(i, (drho_i, acc_i))| {
            let me = &packed[i];
            let (r_i, u_i, rho_i) = (me.pos, me.vel, me.rho);
            let p_i = eos.pressure(rho_i);
            let fluid = FluidForceTerms::<Df, V, N> {
                u: u_i,
                rho: rho_i,
                p: p_i,
                half_grad: me.half_grad,
                eos,
                visc,
                diffusion: PhantomData,
            };
            let wall = WallForceTerms {
                u: u_i,
                p: p_i,
                eos,
                visc: wall_visc,
            };
            // Fluid neighbours first (either loop), then the walls (scalar loop), added on in
            // list order.
            let list = ws.fluid_neighbors.of(i);
            let split = split_at_walls(list, n);
            let mut s = lanes::sums(isa, M::default(), k, packed, &list[..split], r_i, &fluid);
            lanes::add_scalar(M::default(), k, packed, &list[split..], r_i, &wall, &mut s);
            let s = s.as_ref();
            let (div, diff) = (s[0], s[1]);
            let f = VectorOf::<N>::from_fn(|c| s[2 + c]);
            *drho_i = if Df::ACTIVE {
                rho_i * div + density_diffusion::rate(delta_coef, diff)
            } else {
                rho_i * div
            };
            let inv_rho = 1.0 / rho_i;
            let beta = if zones.is_empty() {
                0.0
            } else {
                damping::coefficient(zones, r_i)
            };
            *acc_i = f * inv_rho + gravity - u_i * beta;
        });
}

/// Full evaluation of the state already in `ws.packed`: neighbour lists, then the three
/// passes. Writes `drho` and `acc` (whose contents on entry are ignored: `acc` doubles as
/// scratch for the gradient) and adds the time of each stage to `times`. For an integrator's
/// stages; the evaluation that opens a step is [`evaluate`].
pub fn evaluate_packed<const N: usize>(
    model: &Model<N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
) where
    Dims<N>: Dim,
{
    evaluate_packed_as(model, ws, drho, acc, times, false);
}

/// [`evaluate_packed`] for an integrator's last stage of a step (the one nearest `φ^{n+1}`):
/// with `shifting` on its gradient pass also sums the step's particle shift
/// ([`crate::shifting`]), which the step's `post_step` applies.
pub fn evaluate_last_stage<const N: usize>(
    model: &Model<N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
) where
    Dims<N>: Dim,
{
    evaluate_packed_as(model, ws, drho, acc, times, true);
}

/// [`evaluate_packed`]; `shift_sums`: also sum the step's particle shift when `shifting` is
/// on ([`crate::shifting`]).
fn evaluate_packed_as<const N: usize>(
    model: &Model<N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
    shift_sums: bool,
) where
    Dims<N>: Dim,
{
    // The arithmetic, the kernel and the wall model are chosen once per evaluation.
    match model.params.multiply_add {
        MultiplyAdd::Separate => evaluate_kernel(Separate, model, ws, drho, acc, times, shift_sums),
        MultiplyAdd::Fused => evaluate_kernel(Fused, model, ws, drho, acc, times, shift_sums),
    }
}

/// [`evaluate_packed`] in the arithmetic `m`.
fn evaluate_kernel<M: MulAdd, const N: usize>(
    m: M,
    model: &Model<N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
    shift_sums: bool,
) where
    Dims<N>: Dim,
{
    match (model.params.kernel, model.params.wall_model) {
        (KernelKind::WendlandC2, WallModel::Adami) => evaluate_with(
            m,
            &<WendlandC2<Dims<N>> as Kernel<Dims<N>>>::new(model.h),
            model,
            ws,
            drho,
            acc,
            times,
            shift_sums,
        ),
        (KernelKind::WendlandC4, WallModel::Adami) => evaluate_with(
            m,
            &<WendlandC4<Dims<N>> as Kernel<Dims<N>>>::new(model.h),
            model,
            ws,
            drho,
            acc,
            times,
            shift_sums,
        ),
    }
}

/// [`evaluate_packed`] with kernel `k` in the arithmetic `m`.
fn evaluate_with<M: MulAdd, const N: usize, K: Kernel<Dims<N>>>(
    m: M,
    k: &K,
    model: &Model<N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
    shift_sums: bool,
) where
    Dims<N>: Dim,
{
    let t0 = Instant::now();
    ws.update_neighbors(k.support(), model.skin);
    let t1 = Instant::now();
    wall_pass(k, model, ws);
    let t2 = Instant::now();
    if shift_sums && model.params.shifting != Shifting::None {
        crate::shifting::stage_pass(k, model, ws, acc);
    } else if model.params.density_diffusion == DensityDiffusion::Antuono {
        gradient_pass(k, model.isa, m, ws, acc);
    }
    // Otherwise the records keep `½⟨∇ρ⟩ᴸ = 0` and `L_i` is reported as not inverted (its
    // initial values): no term reads them.
    let t3 = Instant::now();
    force_pass::<M, N, K>(k, model, ws, drho, acc);
    let t4 = Instant::now();
    times.neighbors += (t1 - t0).as_secs_f64();
    times.walls += (t2 - t1).as_secs_f64();
    times.gradient += (t3 - t2).as_secs_f64();
    times.forces += (t4 - t3).as_secs_f64();
}

/// Packs `s` and evaluates it (see [`evaluate_packed`]).
pub fn evaluate<const N: usize>(
    model: &Model<N>,
    s: StateRef<'_, N>,
    ws: &mut Workspace<N>,
    drho: &mut [Real],
    acc: &mut [VectorOf<N>],
    times: &mut StageTimes,
) where
    Dims<N>: Dim,
{
    let t0 = Instant::now();
    ws.pack(s);
    times.integration += t0.elapsed().as_secs_f64();
    evaluate_packed_as(model, ws, drho, acc, times, false);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::viscosity::{Artificial, Laminar};
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// Records on a jittered lattice (`side` per axis, dimension `N`) with random fields, and
    /// for each particle a list of every record within 1.3 × the support (so a third of the
    /// entries lie outside it, as the Verlet skin leaves them), sorted, of every length mod 8.
    fn cloud<const N: usize>(seed: u64, side: usize) -> (Vec<Packed<N>>, Vec<Vec<u32>>)
    where
        Dims<N>: Dim,
    {
        let dx = 0.01;
        let support_sq: Real = 16.0 * dx * dx;
        let mut rng = SmallRng::seed_from_u64(seed);
        let mut rec: Vec<Packed<N>> = Vec::new();
        for cell in 0..side.pow(N as u32) {
            let mut u = || rng.random::<Real>() - 0.5;
            let mut pos = VectorOf::<N>::ZERO;
            for a in 0..N {
                let ia = (cell / side.pow(a as u32)) % side;
                pos[a] = ia as Real * dx + 0.4 * dx * u();
            }
            let vel = VectorOf::<N>::from_fn(|_| u());
            let half_grad = VectorOf::<N>::from_fn(|_| 100.0 * u());
            let rho = 1000.0 + 10.0 * u();
            let vol = <Dims<N> as Dim>::times_h_pow(1.0 + 0.1 * u(), dx);
            rec.push(Packed {
                pos,
                vel,
                half_grad,
                rho,
                vol,
            });
        }
        let r2max = 1.69 * support_sq;
        let lists = (0..rec.len())
            .map(|i| {
                (0..rec.len() as u32)
                    .filter(|&j| {
                        j as usize != i
                            && (rec[i].pos - rec[j as usize].pos).length_squared() < r2max
                    })
                    .collect()
            })
            .collect();
        (rec, lists)
    }

    fn bits(v: &[Real]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Every pass's pair term (gradient; fluid force with Antuono/artificial, Molteni–
    /// Colagrossi/laminar; wall force with laminar no-slip) summed by every vector loop this
    /// CPU runs in the arithmetic `m`, against the scalar loop, bit for bit, over lists of
    /// every length mod 8; returns the scalar sums (for the fused-vs-separate comparison).
    fn check_loops<M: MulAdd, const N: usize, K: Kernel<Dims<N>>>(
        m: M,
        k: &K,
        rec: &[Packed<N>],
        lists: &[Vec<u32>],
    ) -> Vec<Vec<Real>>
    where
        Dims<N>: Dim,
    {
        let eos = LinearEos {
            c0: 30.0,
            rho0: 1000.0,
        };
        let vector: Vec<Isa> = [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .filter(|&i| i.available_for(M::FUSED))
            .collect();
        if vector.len() < 2 {
            eprintln!(
                "vector loops checked ({N}D, fused {}): {vector:?}",
                M::FUSED
            );
        }
        let art = Artificial::new(0.02, k.h(), eos.c0, eos.rho0);
        let lam = Laminar::new(0.5, k.h());
        let mut lengths_mod_8 = [0usize; 8];
        let mut all = Vec::new();
        for (i, list) in lists.iter().enumerate() {
            lengths_mod_8[list.len() % 8] += 1;
            let me = &rec[i];
            let g = GradientTerms { rho_i: me.rho };
            let fa = FluidForceTerms::<Antuono, _, N> {
                u: me.vel,
                rho: me.rho,
                p: eos.pressure(me.rho),
                half_grad: me.half_grad,
                eos,
                visc: art,
                diffusion: PhantomData,
            };
            let fl = FluidForceTerms::<MolteniColagrossi, _, N> {
                visc: lam,
                diffusion: PhantomData,
                u: fa.u,
                rho: fa.rho,
                p: fa.p,
                half_grad: fa.half_grad,
                eos,
            };
            let w = WallForceTerms {
                u: me.vel,
                p: fa.p,
                eos,
                visc: lam,
            };
            let scalar = [
                bits(lanes::sums(Isa::Scalar, m, k, rec, list, me.pos, &g).as_ref()),
                bits(lanes::sums(Isa::Scalar, m, k, rec, list, me.pos, &fa).as_ref()),
                bits(lanes::sums(Isa::Scalar, m, k, rec, list, me.pos, &fl).as_ref()),
                bits(lanes::sums(Isa::Scalar, m, k, rec, list, me.pos, &w).as_ref()),
            ];
            for &isa in &vector {
                let v = [
                    bits(lanes::sums(isa, m, k, rec, list, me.pos, &g).as_ref()),
                    bits(lanes::sums(isa, m, k, rec, list, me.pos, &fa).as_ref()),
                    bits(lanes::sums(isa, m, k, rec, list, me.pos, &fl).as_ref()),
                    bits(lanes::sums(isa, m, k, rec, list, me.pos, &w).as_ref()),
                ];
                for (t, (a, b)) in scalar.iter().zip(&v).enumerate() {
                    assert_eq!(
                        a,
                        b,
                        "{N}D particle {i}, term {t}, {isa:?}, fused {}",
                        M::FUSED
                    );
                }
            }
            let f = lanes::sums(Isa::Scalar, m, k, rec, list, me.pos, &fa);
            assert!(
                f.as_ref()[0] != 0.0 && f.as_ref()[1] != 0.0,
                "the test must sum something"
            );
            all.extend(
                scalar
                    .iter()
                    .map(|b| b.iter().map(|&x| Real::from_bits(x)).collect()),
            );
        }
        // Every tail length (0–7 entries after the last full chunk of 8, so 0–3 after one
        // of 4) was exercised.
        assert!(lengths_mod_8.iter().all(|&c| c > 0), "{lengths_mod_8:?}");
        all
    }

    /// The fused sums are the separate sums to round-off, and not the same bits (the fused
    /// arithmetic is in use). Round-off bound: each sum has ~60 terms whose magnitudes are
    /// bounded by `Σ|term|`; one rounding less per product-sum moves each by ≤ 1 ulp of its
    /// magnitude, so `1e-12` of the row's largest sum is generous and still fails for any
    /// wrong term (those differ at O(1)).
    fn compare_fused_separate(sep: &[Vec<Real>], fus: &[Vec<Real>]) {
        let mut differ = 0;
        for (a, b) in sep.iter().zip(fus) {
            let scale = a
                .iter()
                .fold(0.0 as Real, |m, x| m.max(x.abs()))
                .max(1e-300);
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * scale, "{x} vs {y}");
                differ += usize::from(x.to_bits() != y.to_bits());
            }
        }
        assert!(
            differ > 0,
            "the fused arithmetic changed no bit: not in use"
        );
    }

    /// The vector loops and the scalar loop run the same generic pair terms: their sums must
    /// be equal bit for bit, for every pass's term, every list length mod 8, in 2D and 3D,
    /// for both kernels and in both arithmetics (`multiply_add`).
    #[test]
    fn simd_sums_equal_scalar_sums_bit_for_bit() {
        if !Isa::Avx2.available() && !Isa::Avx512.available() {
            eprintln!("no AVX2 or AVX-512 on this CPU: the scalar loop is the only one used");
        }
        for seed in 0..2 {
            let (rec, lists) = cloud::<2>(seed, 20);
            let k2 = <WendlandC2<Dims<2>> as Kernel<Dims<2>>>::new(0.02);
            let k4 = <WendlandC4<Dims<2>> as Kernel<Dims<2>>>::new(0.02);
            let s = check_loops(Separate, &k2, &rec, &lists);
            let f = check_loops(Fused, &k2, &rec, &lists);
            compare_fused_separate(&s, &f);
            let s = check_loops(Separate, &k4, &rec, &lists);
            let f = check_loops(Fused, &k4, &rec, &lists);
            compare_fused_separate(&s, &f);
        }
        let (rec, lists) = cloud::<3>(7, 8);
        let k3 = <WendlandC2<Dims<3>> as Kernel<Dims<3>>>::new(0.02);
        let s = check_loops(Separate, &k3, &rec, &lists);
        let f = check_loops(Fused, &k3, &rec, &lists);
        compare_fused_separate(&s, &f);
    }
}
