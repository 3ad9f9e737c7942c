//! Thin-surface solid reconstruction: [`terrain`] (2.5D Delaunay, on the canonical
//! plan-view triangulation of [`plan_delaunay`]) for open pits and terrain,
//! [`closed`] (3D Delaunay and a crust-family reconstruction) for closed surfaces
//! such as underground workings, on [`delaunay3`]; [`MethodChoice`] picks one from
//! the points (a height field or not). [`regions`]: the 2.5D meshes made in k-d
//! regions (thesis 2.4), in parallel or as separate processes.

mod closed;
mod delaunay2;
pub mod delaunay3;
mod method;
pub mod regions;
mod terrain;

pub use closed::{ClosedOptions, ClosedReport, Place, closed, closed_from};
pub use delaunay2::{PlanTriangulation, plan_delaunay};
pub use method::{Layering, Method, MethodChoice};
pub use terrain::{TerrainOptions, terrain};

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Why no surface could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconstructError {
    /// Fewer than three distinct points in plan view.
    #[error("only {0} distinct points in plan view: a surface needs at least 3")]
    TooFewPoints(usize),
    /// Every point lies on one line in plan view.
    #[error("all {0} points lie on one line in plan view: nothing to triangulate")]
    Collinear(usize),
    /// Faces were asked to be kept (the setting `mesh` is `keep`) but the input has none.
    #[error("the input has no faces to keep, only points (mesh: keep)")]
    NoFaces,
    /// Every point lies in one plane: no volume to enclose.
    #[error(
        "all {points} points lie in one plane (normal {:.3}, {:.3}, {:.3}): a closed surface needs points around a volume; mesh them as terrain (set the `method` setting to terrain)",
        normal[0], normal[1], normal[2]
    )]
    Flat {
        /// Points given.
        points: usize,
        /// Unit normal of the plane.
        normal: [f64; 3],
    },
    /// The triangulator refused a point.
    #[error("the triangulator refused the points: {0}")]
    Triangulator(String),
}

/// A length that is absolute (file units) or relative to a mesh's typical edge (`@x`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// In file units.
    Absolute(f64),
    /// x times a reference length (mean or median edge, per option).
    Relative(f64),
}

impl Length {
    /// The length in file units for a given reference length.
    pub fn resolve(self, reference: f64) -> f64 {
        match self {
            Length::Absolute(x) => x,
            Length::Relative(x) => x * reference,
        }
    }
}

impl fmt::Display for Length {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Length::Absolute(x) => write!(f, "{x}"),
            Length::Relative(x) => write!(f, "@{x}"),
        }
    }
}

impl FromStr for Length {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        let (rel, num) = match s.strip_prefix('@') {
            Some(rest) => (true, rest),
            None => (false, s),
        };
        let x: f64 = num.parse().map_err(|_| {
            format!("'{s}' is not a length: write a number (e.g. 2.5) or @factor (e.g. @0.1)")
        })?;
        if !(x.is_finite() && x > 0.0) {
            return Err(format!("'{s}' must be a positive finite number"));
        }
        Ok(if rel { Length::Relative(x) } else { Length::Absolute(x) })
    }
}

impl Serialize for Length {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Length {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Longest edge a border triangle of the 2.5D triangulation may have: the long thin
/// triangles a convex hull adds around the data are peeled off from the border in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaxEdge {
    /// Keep the whole convex hull.
    None,
    /// Peel border triangles with an edge longer than this (`@x`: x times the median edge).
    Length(Length),
}

impl Default for MaxEdge {
    fn default() -> Self {
        MaxEdge::Length(Length::Relative(TerrainOptions::DEFAULT_MAX_EDGE_FACTOR))
    }
}

impl fmt::Display for MaxEdge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MaxEdge::None => write!(f, "none"),
            MaxEdge::Length(l) => l.fmt(f),
        }
    }
}

impl FromStr for MaxEdge {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim().eq_ignore_ascii_case("none") { Ok(MaxEdge::None) } else { s.parse().map(MaxEdge::Length) }
    }
}

impl Serialize for MaxEdge {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for MaxEdge {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// How far the surface may move to need fewer brushes (issue 6's reduction): triangles
/// within this distance of one plane merge into one polygon brush, and the surface may
/// be simplified by edge collapse so long as no point of it moves further than this
/// (Hausdorff distance to the survey surface).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Tolerance {
    /// Keep every triangle as its own brush (the thesis's one prism a face).
    None,
    /// Chosen from the data: [`Tolerance::AUTO_FACTOR`] times the median edge (2 cm for a
    /// metre-spaced scan).
    #[default]
    Auto,
    /// A length in file units, or `@x` times the median edge.
    Length(Length),
}

impl Tolerance {
    /// `auto`'s fraction of the median edge length.
    pub const AUTO_FACTOR: f64 = 0.02;

    /// The tolerance in file units for a surface whose median edge is `median_edge`
    /// (`None`: no reduction).
    pub fn resolve(self, median_edge: f64) -> Option<f64> {
        let t = match self {
            Tolerance::None => return None,
            Tolerance::Auto => Tolerance::AUTO_FACTOR * median_edge,
            Tolerance::Length(l) => l.resolve(median_edge),
        };
        (t.is_finite() && t > 0.0).then_some(t)
    }
}

impl fmt::Display for Tolerance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tolerance::None => write!(f, "none"),
            Tolerance::Auto => write!(f, "auto"),
            Tolerance::Length(l) => l.fmt(f),
        }
    }
}

impl FromStr for Tolerance {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" | "off" | "0" => Ok(Tolerance::None),
            "auto" => Ok(Tolerance::Auto),
            _ => s
                .parse()
                .map(Tolerance::Length)
                .map_err(|e| format!("{e}; or `auto` (from the data) or `none` (no reduction)")),
        }
    }
}

impl Serialize for Tolerance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Tolerance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_parse_and_print() {
        assert_eq!("@0.1".parse::<Length>(), Ok(Length::Relative(0.1)));
        assert_eq!("2.5".parse::<Length>(), Ok(Length::Absolute(2.5)));
        assert!("-1".parse::<Length>().is_err());
        assert!("@x".parse::<Length>().is_err());
        assert_eq!(Length::Relative(0.1).to_string(), "@0.1");
        assert_eq!("none".parse::<MaxEdge>(), Ok(MaxEdge::None));
        assert_eq!(Length::Relative(3.0).resolve(2.0), 6.0);
    }

    #[test]
    fn tolerances_parse_print_and_resolve() {
        assert_eq!("auto".parse::<Tolerance>(), Ok(Tolerance::Auto));
        assert_eq!("none".parse::<Tolerance>(), Ok(Tolerance::None));
        assert_eq!("0.05".parse::<Tolerance>(), Ok(Tolerance::Length(Length::Absolute(0.05))));
        assert!("-1".parse::<Tolerance>().is_err());
        assert_eq!(Tolerance::Length(Length::Relative(0.1)).to_string(), "@0.1");
        assert_eq!(Tolerance::Auto.resolve(1.0), Some(0.02));
        assert_eq!(Tolerance::Length(Length::Relative(0.1)).resolve(3.0), Some(0.30000000000000004));
        assert_eq!(Tolerance::None.resolve(1.0), None);
        assert_eq!(Tolerance::Auto.resolve(0.0), None);
    }
}
