//! Numeric aliases and small helpers, kept in one place so that a later switch to `f32` or to
//! 3D touches this file only.

/// Floating-point type of every physical quantity.
pub type Real = f64;
/// 2D vector of [`Real`].
pub type Vec2 = glam::DVec2;
/// 2×2 matrix of [`Real`] (column-major, glam convention).
pub type Mat2 = glam::DMat2;

/// π in [`Real`].
pub const PI: Real = std::f64::consts::PI;
