//! Physical terms of the δ-SPH model, one module per term. Each module holds the pair (or
//! per-particle) formula; the loops that sum them over neighbours live in [`crate::forces`].
pub mod continuity;
pub mod damping;
pub mod density_diffusion;
pub mod energy;
pub mod equation_of_state;
pub mod momentum;
pub mod renormalisation;
pub mod viscosity;
