//! What one input file holds: vertices, triangles and what was found in it.

use crate::geom::DVec3;
use serde::Serialize;

/// A recoverable problem: an entity skipped, a degenerate face dropped.
/// Shown by the CLI on stderr and by the web app in its problem list.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Warning {
    /// File (or stage) the warning is about.
    pub source: String,
    /// 1-based line, when the warning is about a place in a text file.
    pub line: Option<usize>,
    /// Entity type and handle or index, e.g. `3DSOLID #12` or `triangle 4031`.
    pub entity: Option<String>,
    /// What happened and what was done about it.
    pub message: String,
}

impl Warning {
    /// A warning about a whole source.
    pub fn new(source: impl Into<String>, message: impl Into<String>) -> Self {
        Warning { source: source.into(), line: None, entity: None, message: message.into() }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(entity) = &self.entity {
            write!(f, " ({entity})")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Counts of what a reader found, in the thesis's terms
/// ("dataset1.dxf contains 0 points, 0 segments, 82852 faces, 0 curves").
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SurveyCounts {
    /// Lone points (POINT entities, rows of a point file).
    pub points: usize,
    /// Line segments and polyline segments (their end points are kept as points).
    pub segments: usize,
    /// Faces as read (a 4-sided 3DFACE counts once, though it becomes two triangles).
    pub faces: usize,
    /// Curves and other entities that were skipped (arcs, splines, solids, text ...).
    pub skipped: usize,
    /// Polylines (Surpac string segments) among the segments.
    pub polylines: usize,
    /// Curves (arcs, circles, ellipses, splines, polyline bulges) turned into points.
    pub curves: usize,
    /// Points in the file that were left out (classification filter, thinning).
    pub left_out: usize,
}

/// One input data set in its own coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Survey {
    /// File name, used in messages.
    pub name: String,
    /// Every vertex and point read, in file units (metres for survey data).
    pub vertices: Vec<DVec3>,
    /// Triangles indexing `vertices`, counter-clockwise as found in the file.
    pub triangles: Vec<[u32; 3]>,
    /// What was found.
    pub counts: SurveyCounts,
    /// Recoverable problems met while reading.
    pub warnings: Vec<Warning>,
}
