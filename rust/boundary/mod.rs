//! Solid boundaries.
pub mod adami;
