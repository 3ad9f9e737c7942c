//! Geometry that tells the engineer something (thesis 3.2, 4.5).

pub mod measures;
pub mod report;
pub mod rmat;
pub mod skeleton;
pub mod tets;
pub mod thresholds;

pub use measures::{Measures, measure};
pub use report::{GeometryReport, RegionReport, Section, SkeletonReport};
