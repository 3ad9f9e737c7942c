//! Which reconstruction fits the points: a height field (open pits, terrain: 2.5D
//! Delaunay) or a closed surface (underground workings: 3D Delaunay and the crust).
//!
//! A height field holds one surface over each spot of the plan; a closed surface holds
//! at least two (floor and roof) with empty space between. So the plan is cut into
//! square cells about two sample spacings wide, and a cell is layered when the
//! heights of its points leave a gap wider than [`Layering::GAP_CELLS`] cells. On a
//! height field, however steep, the heights in a cell run on without such gaps; under
//! a roof most cells away from the walls have one.

use crate::geom::DVec3;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// How points become a surface (`--method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Decide from the points: closed when they are layered (see [`Layering`]).
    #[default]
    Auto,
    /// 2.5D Delaunay: a height field (open pits, terrain).
    Terrain,
    /// 3D Delaunay and the crust: a closed surface (underground workings, caves).
    Closed,
}

impl Method {
    /// The name used by `--method` and the page.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Terrain => "terrain",
            Method::Closed => "closed",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Method::Auto),
            "terrain" => Ok(Method::Terrain),
            "closed" => Ok(Method::Closed),
            other => Err(format!("'{other}' is not a method: use terrain, closed or auto")),
        }
    }
}

/// How layered the points are in plan view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Layering {
    /// Plan cells holding points.
    pub cells: usize,
    /// Cells whose heights leave a gap (a floor and a roof over it).
    pub layered: usize,
    /// Cell size (file units).
    pub cell: f64,
}

impl Layering {
    /// A gap wider than this many cells separates two layers.
    pub const GAP_CELLS: f64 = 2.0;
    /// Cells about this many sample spacings wide (on a height field: about four
    /// points a cell).
    pub const CELL_SPACINGS: f64 = 2.0;
    /// [`Method::Auto`] picks closed when at least this fraction of the cells is layered.
    pub const DEFAULT_CLOSED_FRACTION: f64 = 0.05;

    /// The layered fraction of the cells.
    pub fn fraction(&self) -> f64 {
        if self.cells == 0 { 0.0 } else { self.layered as f64 / self.cells as f64 }
    }

    /// Measure the points.
    pub fn of(points: &[DVec3]) -> Layering {
        let finite: Vec<DVec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
        let n = finite.len();
        if n < 4 {
            return Layering::default();
        }
        let (mut lo, mut hi) = (finite[0], finite[0]);
        for p in &finite {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let size = hi - lo;
        // Plan area the points cover, refined from the box: a cell size from the area,
        // the area from the cells it fills.
        let mut area = size.x.max(0.0) * size.y.max(0.0);
        let mut cell = 0.0;
        for _ in 0..4 {
            let c = Self::CELL_SPACINGS * (area / n as f64).sqrt();
            if !(c.is_finite() && c > 0.0) {
                break;
            }
            cell = c;
            area = cells(&finite, lo, c).len() as f64 * c * c;
        }
        if cell <= 0.0 {
            // Everything over one spot of the plan: no height field.
            return Layering { cells: 1, layered: 1, cell: size.z };
        }
        let keys = cells(&finite, lo, cell);
        let mut sorted: Vec<(u64, f64)> = finite.iter().map(|p| (key(*p, lo, cell), p.z)).collect();
        sorted.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let gap = Self::GAP_CELLS * cell;
        let mut layered = 0;
        let mut start = 0;
        while start < sorted.len() {
            let mut end = start + 1;
            let mut split = false;
            while end < sorted.len() && sorted[end].0 == sorted[start].0 {
                split |= sorted[end].1 - sorted[end - 1].1 > gap;
                end += 1;
            }
            layered += usize::from(split);
            start = end;
        }
        Layering { cells: keys.len(), layered, cell }
    }

    /// What [`Method::Auto`] makes of it.
    pub fn method(&self) -> Method {
        if self.fraction() >= Self::DEFAULT_CLOSED_FRACTION { Method::Closed } else { Method::Terrain }
    }
}

impl fmt::Display for Layering {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} of {} plan cells ({:.1} %, cells of {:.3} units) have points above and below an empty gap",
            self.layered,
            self.cells,
            100.0 * self.fraction(),
            self.cell
        )
    }
}

fn key(p: DVec3, lo: DVec3, cell: f64) -> u64 {
    let ix = ((p.x - lo.x) / cell).floor().clamp(0.0, u32::MAX as f64) as u64;
    let iy = ((p.y - lo.y) / cell).floor().clamp(0.0, u32::MAX as f64) as u64;
    (ix << 32) | iy
}

/// The occupied cells' keys, sorted and distinct.
fn cells(points: &[DVec3], lo: DVec3, cell: f64) -> Vec<u64> {
    let mut k: Vec<u64> = points.iter().map(|p| key(*p, lo, cell)).collect();
    k.sort_unstable();
    k.dedup();
    k
}

/// The method the points call for, and the measure when it was decided (auto).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MethodChoice {
    /// Terrain or closed.
    pub method: Method,
    /// The layering, when [`Method::Auto`] decided.
    pub layering: Option<Layering>,
}

impl MethodChoice {
    /// Resolve `asked` for these points.
    pub fn new(asked: Method, points: &[DVec3]) -> MethodChoice {
        match asked {
            Method::Auto => {
                let l = Layering::of(points);
                MethodChoice { method: l.method(), layering: Some(l) }
            }
            m => MethodChoice { method: m, layering: None },
        }
    }
}

impl fmt::Display for MethodChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.layering {
            None => write!(f, "method {}", self.method),
            Some(l) => {
                let why = match l.method() {
                    Method::Closed => "a closed surface, not a height field",
                    _ => "a height field",
                };
                write!(
                    f,
                    "method {} (auto: {l}; {why}; at least {:.0} % means closed; choose with method terrain|closed)",
                    self.method,
                    100.0 * Layering::DEFAULT_CLOSED_FRACTION
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::demo::{PitOptions, TunnelOptions, tunnel_points};

    #[test]
    fn names_parse_and_print() {
        for m in [Method::Auto, Method::Terrain, Method::Closed] {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
        }
        assert!("tin".parse::<Method>().unwrap_err().contains("terrain, closed or auto"));
    }

    #[test]
    fn a_pit_is_a_height_field_and_tunnels_are_not() {
        let pit = crate::demo::pit(&PitOptions { grid: 60, ..PitOptions::default() });
        let s = crate::read::read("pit.xyz", &pit, &crate::read::ReadOptions::default()).unwrap();
        let l = Layering::of(&s.vertices);
        assert_eq!(l.method(), Method::Terrain, "{l}");
        assert!(l.cells > 100 && l.fraction() < 0.01, "{l}");
        // Sparse (thesis-sized) and dense samplings of the network.
        for points in [6_813, 40_000] {
            let t = tunnel_points(&TunnelOptions::with_points(points));
            let l = Layering::of(&t.points);
            assert_eq!(l.method(), Method::Closed, "{points}: {l}");
            assert!(l.fraction() > 2.0 * Layering::DEFAULT_CLOSED_FRACTION, "{points}: {l}");
        }
        let c = MethodChoice::new(Method::Auto, &s.vertices);
        assert!(c.to_string().starts_with("method terrain (auto: "), "{c}");
        assert_eq!(MethodChoice::new(Method::Closed, &s.vertices).layering, None);
    }

    #[test]
    fn degenerate_points_decide_without_failing() {
        assert_eq!(Layering::of(&[]).method(), Method::Terrain);
        let column: Vec<DVec3> = (0..10).map(|i| DVec3::new(1.0, 2.0, i as f64)).collect();
        assert_eq!(Layering::of(&column).method(), Method::Closed);
        let sheet: Vec<DVec3> = (0..100).map(|i| DVec3::new((i % 10) as f64, (i / 10) as f64, 0.0)).collect();
        assert_eq!(Layering::of(&sheet).method(), Method::Terrain);
        let nan = vec![DVec3::NAN; 10];
        assert_eq!(Layering::of(&nan).cells, 0);
    }
}
