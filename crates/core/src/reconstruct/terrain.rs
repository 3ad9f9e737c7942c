use super::delaunay2::plan_delaunay;
use super::{MaxEdge, ReconstructError};
use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};
use crate::survey::Warning;
use rayon::prelude::*;

/// Options for [`terrain`].
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct TerrainOptions {
    /// Peel long border triangles.
    pub max_edge: MaxEdge,
}

impl TerrainOptions {
    /// Default `max_edge`: border edges longer than this many median edges are peeled.
    pub const DEFAULT_MAX_EDGE_FACTOR: f64 = 8.0;
}

/// 2.5D Delaunay: triangulate the points in plan view (x, y) with spade's bulk
/// loader, keep their heights, and peel the long thin border triangles the convex
/// hull adds. Triangles come out counter-clockwise seen from above.
///
/// Points that share a plan position with an earlier one (vertical walls,
/// overhangs) cannot be represented in 2.5D: all but one are left out and counted
/// in a warning.
///
/// # Errors
/// Too few points or all of them on one line in plan view.
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, reconstruct::{terrain, TerrainOptions, MaxEdge}};
/// let pts = vec![DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 2.0),
///                DVec3::new(0.0, 1.0, 3.0), DVec3::new(1.0, 1.0, 4.0)];
/// let mut opts = TerrainOptions::default();
/// opts.max_edge = MaxEdge::None;
/// let (mesh, _) = terrain(&pts, &opts).unwrap();
/// assert_eq!(mesh.triangles.len(), 2);
/// ```
pub fn terrain(points: &[DVec3], opts: &TerrainOptions) -> Result<(Mesh, Vec<Warning>), ReconstructError> {
    let dt = plan_delaunay(points)?;
    finish(points, dt.triangles, dt.dropped.len(), opts)
}

/// The second half of [`terrain`], shared with the k-d regions: from the plan-view
/// Delaunay triangles of `points` (with `dropped` points left out for sharing a plan
/// position) to the surface: triangles in a fixed order, long border triangles peeled.
///
/// # Errors
/// Fewer than three distinct plan positions, or no triangle (all on one line).
pub(crate) fn finish(
    points: &[DVec3],
    mut triangles: Vec<[u32; 3]>,
    dropped: usize,
    opts: &TerrainOptions,
) -> Result<(Mesh, Vec<Warning>), ReconstructError> {
    let mut warnings = Vec::new();
    let kept = points.len() - dropped;
    if kept < 3 {
        return Err(ReconstructError::TooFewPoints(kept));
    }
    if triangles.is_empty() {
        return Err(ReconstructError::Collinear(kept));
    }
    if dropped > 0 {
        warnings.push(Warning::new(
            "reconstruct",
            format!(
                "{dropped} points share a plan position with another point and were left out of the 2.5D surface (vertical walls or overhangs need the 3D reconstruction)"
            ),
        ));
    }
    // The output depends only on the triangle set: each triangle starts at its lowest
    // corner (winding kept), then they are sorted.
    for t in &mut triangles {
        let m = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
        t.rotate_left(m);
    }
    triangles.par_sort_unstable();
    let mut mesh = Mesh::new(points.to_vec(), triangles);
    if let MaxEdge::Length(len) = opts.max_edge {
        let limit = len.resolve(mesh.median_edge_length());
        let peeled = peel(&mut mesh, limit);
        if peeled > 0 {
            warnings.push(Warning::new(
                "reconstruct",
                format!(
                    "peeled {peeled} border triangles with an edge longer than {limit:.3} (max edge {len})"
                ),
            ));
        }
    }
    Ok((mesh, warnings))
}

/// Remove border triangles whose border edge is longer than `limit`, working in
/// from the hull until none is left. Returns how many were removed.
fn peel(mesh: &mut Mesh, limit: f64) -> usize {
    let adj = Adjacency::new(mesh);
    let n = mesh.triangles.len();
    let mut removed = vec![false; n];
    let long_open_edge = |t: usize, removed: &[bool]| -> bool {
        let c = mesh.corners(t);
        (0..3).any(|e| {
            let nb = adj.neighbours[t][e];
            let open = nb == NO_NEIGHBOUR || removed[nb as usize];
            open && c[e].distance(c[(e + 1) % 3]) > limit
        })
    };
    let mut stack: Vec<usize> = (0..n).filter(|&t| adj.neighbours[t].contains(&NO_NEIGHBOUR)).collect();
    stack.reverse();
    let mut count = 0;
    while let Some(t) = stack.pop() {
        if removed[t] || !long_open_edge(t, &removed) {
            continue;
        }
        // Keep at least one triangle.
        if count + 1 >= n {
            break;
        }
        removed[t] = true;
        count += 1;
        for &nb in adj.neighbours[t].iter().rev() {
            if nb != NO_NEIGHBOUR && !removed[nb as usize] {
                stack.push(nb as usize);
            }
        }
    }
    let mut i = 0;
    mesh.triangles.retain(|_| {
        i += 1;
        !removed[i - 1]
    });
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<DVec3> {
        let mut v = Vec::new();
        for j in 0..n {
            for i in 0..n {
                v.push(DVec3::new(i as f64, j as f64, ((i * j) % 3) as f64 * 0.1));
            }
        }
        v
    }

    #[test]
    fn grid_gives_two_triangles_per_cell_facing_up() {
        let pts = grid(10);
        let (m, w) = terrain(&pts, &TerrainOptions::default()).unwrap();
        assert_eq!(m.triangles.len(), 2 * 9 * 9);
        assert!(w.is_empty(), "{w:?}");
        for t in 0..m.triangles.len() {
            assert!(m.normal(t).z > 0.0);
        }
        // Plan area of the grid is exactly 81.
        let plan: f64 = (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                0.5 * ((b - a).truncate().perp_dot((c - a).truncate()))
            })
            .sum();
        assert!((plan - 81.0).abs() < 1e-9);
    }

    #[test]
    fn far_outlier_triangles_are_peeled() {
        let mut pts = grid(10);
        pts.push(DVec3::new(60.0, 4.5, 0.0));
        let (m, w) = terrain(&pts, &TerrainOptions::default()).unwrap();
        assert_eq!(m.triangles.len(), 2 * 9 * 9);
        assert_eq!(w.len(), 1);
        let opts = TerrainOptions { max_edge: MaxEdge::None };
        let (m, _) = terrain(&pts, &opts).unwrap();
        assert!(m.triangles.len() > 2 * 9 * 9);
    }

    #[test]
    fn points_sharing_a_plan_position_are_counted_and_output_is_order_free() {
        let mut pts = grid(6);
        pts.push(DVec3::new(2.0, 2.0, 9.0));
        let (m, w) = terrain(&pts, &TerrainOptions::default()).unwrap();
        assert_eq!(m.triangles.len(), 2 * 5 * 5);
        assert_eq!(w.len(), 1, "{w:?}");
        // One of the two points at (2, 2) is kept: the surface is the same grid.
        let plan_area: f64 = (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                0.5 * (b - a).truncate().perp_dot((c - a).truncate())
            })
            .sum();
        assert!((plan_area - 25.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_or_collinear_points_are_errors() {
        let two = [DVec3::ZERO, DVec3::X];
        assert!(matches!(terrain(&two, &TerrainOptions::default()), Err(ReconstructError::TooFewPoints(2))));
        let line: Vec<DVec3> = (0..5).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        assert!(matches!(terrain(&line, &TerrainOptions::default()), Err(ReconstructError::Collinear(5))));
    }
}
