//! # rsph — δ-SPH for violent free-surface flows
//!
//! A 2D weakly compressible SPH solver (δ-SPH) with Adami dummy-particle walls, written for
//! multi-droplet impact on a free surface (Zheng, Zhou & Zhang 2024, Chinese J. Comput. Mech.
//! 41(6)). The model in one page:
//!
//! ```text
//! Dρ_i/Dt = ρ_i Σ_j u_ij·∇_iW_ij V_j + δ h c0 D_i                       continuity + δ-term
//! Du_i/Dt = −(1/ρ_i) Σ_j (p_i + p_j) ∇_iW_ij V_j + g
//!           + α h c0 (ρ0/ρ_i) Σ_j π_ij ∇_iW_ij V_j − β((D−s)/D)² u_i      momentum
//! p       = c0² (ρ − ρ0)                                               equation of state
//! ```
//!
//! | module | term |
//! |---|---|
//! | [`dim`] | the dimension as a type parameter: vectors, matrices, cells, bounds |
//! | [`kernel`] | Wendland C2 and C4 kernels `W`, `∇W` (any dimension) |
//! | [`neighbors`] | cell-linked list and its brute-force twin |
//! | [`physics::equation_of_state`] | linear EOS |
//! | [`physics::renormalisation`] | `L_i`, renormalised `⟨∇ρ⟩ᴸ` |
//! | [`physics::continuity`] | velocity divergence |
//! | [`physics::density_diffusion`] | Antuono δ-term |
//! | [`physics::momentum`], [`physics::viscosity`] | pressure, artificial viscosity |
//! | [`physics::damping`] | wall damping zones |
//! | [`boundary::adami`] | wall pressure extrapolation |
//! | [`integrator`] | integrator seam (`TimeIntegrator`: advance, post-step hook, close), predictor–corrector, CFL step |
//! | [`forces`] | the neighbour passes: each pass's pair term, composed of the physics terms |
//! | [`lanes`] | neighbour loops (scalar, AVX2): gather, list-order accumulation |
//! | [`simd`] | lane types (`f64`, AVX2 `F64x4`) the pair terms are generic over |
//! | [`free_surface`] | free-surface flag and normal (Marrone et al. 2010) |
//! | [`periodic`] | image boundaries: periodic axes (position wrap) and symmetry planes (reflection), ghost images |
//! | [`params`] | every solver parameter, its default, rule and doc (the one schema) |
//! | [`simulation`] | state, stepping, divergence detection, probes, energies |
//! | [`probe`] | SPH interpolation at points (live and post-run probes) |
//! | [`cluster`] | connected components for the impact metrics |
//! | [`consistency`] | initial particles against dx and c0: walls, duplicates, spacing |
//! | [`guard`] | run requests that cannot be done: clock resolution, step count |
//!
//! Determinism: every hot loop is a per-particle gather over a fixed neighbour order, and the
//! only parallel reductions are maxima, so results are bitwise identical for any thread count.
//!
//! ## References
//! - Adami, Hu, Adams (2012), J. Comput. Phys. 231, 7057, doi:10.1016/j.jcp.2012.05.005
//! - Antuono, Colagrossi, Marrone, Molteni (2010), Comput. Phys. Commun. 181, 532,
//!   doi:10.1016/j.cpc.2009.11.002
//! - Marrone, Antuono, Colagrossi, Colicchio, Le Touzé, Graziani (2011), Comput. Methods Appl.
//!   Mech. Eng. 200, 1526, doi:10.1016/j.cma.2010.12.016
//! - Dehnen, Aly (2012), MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x
//! - Monaghan (1989), J. Comput. Phys. 82, 1, doi:10.1016/0021-9991(89)90032-6
//! - Monaghan (1992), Annu. Rev. Astron. Astrophys. 30, 543,
//!   doi:10.1146/annurev.aa.30.090192.002551
#![warn(missing_docs)]

pub mod boundary;
pub mod cluster;
pub mod consistency;
pub mod dim;
pub mod error;
pub mod forces;
pub mod free_surface;
pub mod guard;
pub mod integrator;
pub mod kernel;
pub mod lanes;
pub mod math;
pub mod neighbors;
pub mod outflow;
pub mod params;
pub mod periodic;
pub mod physics;
pub mod probe;
pub mod shifting;
pub mod simd;
pub mod simulation;
pub mod state;

pub use boundary::adami::WallSlip;
pub use error::{ConfigError, Diverged, DivergenceKind};
pub use math::{Real, Vec2};
pub use outflow::{OpenFaces, Outflow};
pub use params::{
    DensityDiffusion, Integrator, KernelKind, MultiplyAdd, ParamValue, Params, Selector, Shifting,
    Viscosity, WallModel,
};
pub use physics::damping::DampingZone;
pub use simulation::{InitialState, Simulation};

#[cfg(feature = "python")]
mod python;
