//! Geometry that tells the engineer something (thesis 3.2, 4.5).

pub mod rmat;
pub mod tets;
pub mod thresholds;
