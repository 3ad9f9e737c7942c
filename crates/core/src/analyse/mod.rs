//! Geometry that tells the engineer something (thesis 3.2, 4.5).

pub mod measures;
pub mod report;
pub mod tets;

pub use measures::{Measures, measure};
pub use report::{GeometryReport, Section};
