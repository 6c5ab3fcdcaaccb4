//! Time integration.
pub mod predictor_corrector;
pub mod timestep;
