//! Smoothing kernels.
pub mod wendland_c2;
pub use wendland_c2::WendlandC2;
