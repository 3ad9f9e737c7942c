//! Core geometry (f64, origin-shifted) to GPU-ready f32 arrays.
//!
//! The core hands out positions relative to `stats.origin`, so the values are small
//! (metres from the survey centre) and f32 keeps millimetres.

use quarry_core::DVec3;
use quarry_core::bsp::BrushTree;
use quarry_core::solid::{Level, brush_faces};

/// `xyz xyz ...` as f32.
pub fn positions_f32(points: &[DVec3]) -> Vec<f32> {
    let mut out = Vec::with_capacity(points.len() * 3);
    for p in points {
        out.extend_from_slice(&[p.x as f32, p.y as f32, p.z as f32]);
    }
    out
}

/// Triangles flattened into an index list.
pub fn indices_u32(triangles: &[[u32; 3]]) -> Vec<u32> {
    triangles.iter().flatten().copied().collect()
}

/// The level's surface brushes as triangles for the view, in the surface's frame
/// (file units relative to `origin`, as the surface's positions): each face of each
/// brush fanned from its first corner, the brush shrunk by `shrink` (0..1) towards its
/// centre so neighbours stand apart (an exploded view). Returns (corners, triangles,
/// brushes drawn). The hull's slabs are left out: they would hide the level.
pub fn brush_mesh(level: &Level, origin: DVec3, shrink: f64) -> (Vec<DVec3>, Vec<[u32; 3]>, usize) {
    let (scale, units) = (level.units.scale, DVec3::from_array(level.units.origin));
    let to_surface = |p: DVec3| p / scale + units - origin;
    let keep = 1.0 - shrink.clamp(0.0, 0.95);
    let (mut corners, mut triangles, mut brushes) = (Vec::new(), Vec::new(), 0);
    for brush in level.brushes.iter().filter(|b| b.source.is_surface()) {
        let faces = brush_faces(brush);
        let all: Vec<DVec3> = faces.iter().flat_map(|(_, c)| c.iter().copied()).collect();
        if all.is_empty() {
            continue;
        }
        let centre = all.iter().copied().sum::<DVec3>() / all.len() as f64;
        brushes += 1;
        for (_, face) in &faces {
            let first = corners.len() as u32;
            corners.extend(face.iter().map(|&p| to_surface(centre + (p - centre) * keep)));
            for k in 1..face.len() as u32 - 1 {
                triangles.push([first, first + k, first + k + 1]);
            }
        }
    }
    (corners, triangles, brushes)
}

/// A run of neighbouring surface triangles and the box around them: what the view
/// leaves out when the box is outside the camera's frustum (the walkthrough sees a
/// fraction of a large level, and a software rasteriser pays for every vertex).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chunk {
    /// First index of the run in the re-ordered index list.
    pub first: u32,
    /// Indices in the run (three a triangle).
    pub count: u32,
    /// Lowest corner of the triangles' box.
    pub lo: [f32; 3],
    /// Highest corner.
    pub hi: [f32; 3],
}

/// The triangles of `indices` (over `positions`, xyz f32) re-ordered into chunks of at
/// most `per` triangles that lie close together: the triangles' centroids split at the
/// median of the box's longest side, again and again (a k-d tree's leaves, left to
/// right). Every triangle is kept once and as it was; ties go by the triangle's place,
/// so the order is the same on every run. Triangles naming a missing corner are left
/// out (as the GPU would draw nothing of them).
pub fn chunked(positions: &[f32], indices: &[u32], per: usize) -> (Vec<u32>, Vec<Chunk>) {
    let corner = |i: u32| -> Option<[f32; 3]> {
        let i = i as usize * 3;
        positions.get(i..i + 3).map(|c| [c[0], c[1], c[2]])
    };
    // (centroid, triangle)
    let mut tris: Vec<([f32; 3], usize)> = indices
        .as_chunks::<3>()
        .0
        .iter()
        .enumerate()
        .filter_map(|(t, tri)| {
            let (a, b, c) = (corner(tri[0])?, corner(tri[1])?, corner(tri[2])?);
            Some(([0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0), t))
        })
        .collect();
    let per = per.max(1);
    let (mut out, mut chunks) = (Vec::with_capacity(tris.len() * 3), Vec::new());
    let mut stack = vec![(0, tris.len())];
    while let Some((from, to)) = stack.pop() {
        let run = &mut tris[from..to];
        if run.len() > per {
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for (c, _) in run.iter() {
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
            let mid = run.len() / 2;
            run.select_nth_unstable_by(mid, |x, y| x.0[axis].total_cmp(&y.0[axis]).then(x.1.cmp(&y.1)));
            // Right half pushed first: the left one is taken (and written) first.
            stack.push((from + mid, to));
            stack.push((from, from + mid));
            continue;
        }
        if run.is_empty() {
            continue;
        }
        run.sort_unstable_by_key(|&(_, t)| t);
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        let first = out.len() as u32;
        for &(_, t) in run.iter() {
            for &i in &indices[t * 3..t * 3 + 3] {
                out.push(i);
                let p = corner(i).unwrap_or_default();
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        chunks.push(Chunk { first, count: out.len() as u32 - first, lo, hi });
    }
    (out, chunks)
}

/// The skeleton's colour in the view (bright yellow, over any surface colour).
pub const SKELETON_COLOR: [u8; 4] = [255, 232, 0, 255];
/// The portals' outlines (magenta).
pub const PORTAL_COLOR: [u8; 4] = [255, 0, 255, 255];

/// The colour of a region: segments in cool shades (cyan to violet), junctions in warm
/// ones (orange to yellow), neighbouring indices far apart in hue (golden-ratio steps).
pub fn region_color(junction: bool, index: u32) -> [u8; 4] {
    let t = (f64::from(index) * 0.618_034).fract();
    let (lo, hi) = if junction { (15.0, 55.0) } else { (170.0, 290.0) };
    let hue = lo + (hi - lo) * t;
    let value = if junction { 0.95 } else { 0.75 + 0.2 * (f64::from(index) * 0.381_966).fract() };
    hsv(hue, 0.8, value)
}

fn hsv(hue: f64, s: f64, v: f64) -> [u8; 4] {
    let c = v * s;
    let h = (hue / 60.0).rem_euclid(6.0);
    let x = c * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let u = |f: f64| ((f + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    [u(r), u(g), u(b), 255]
}

/// Triangles unshared, each corner its own vertex, coloured per triangle:
/// (xyz f32 per corner, RGBA per corner). `color(t)` gives triangle `t`'s colour.
pub fn colored_triangles(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    color: impl Fn(usize) -> [u8; 4],
) -> Colored {
    let mut positions = Vec::with_capacity(triangles.len() * 9);
    let mut colors = Vec::with_capacity(triangles.len() * 12);
    for (t, tri) in triangles.iter().enumerate() {
        let c = color(t);
        for &v in tri {
            let p = points[v as usize];
            positions.extend_from_slice(&[p.x as f32, p.y as f32, p.z as f32]);
            colors.extend_from_slice(&c);
        }
    }
    (positions, colors)
}

/// Corners (xyz f32) and their colours (RGBA), for a coloured mesh or a line list.
pub type Colored = (Vec<f32>, Vec<u8>);

/// The overlap faces' colour (red) and the rest of the surface's (grey) in their view.
pub const OVERLAP_COLOR: [u8; 4] = [255, 0, 0, 255];
pub const PLAIN_COLOR: [u8; 4] = [150, 150, 150, 255];

/// The overlap view: the surface (`positions` xyz f32, `indices` triangles) in grey and
/// the overlap faces as found (`faces`: three xyz f32 corners a face) in red, each
/// corner its own vertex (xyz f32, RGBA); and the faces' outlines as a red line list, to
/// be drawn over everything (a handler that moved the surface, as deform does, may
/// have put the faces as found behind it). Indices past the positions are skipped.
pub fn overlap_view(positions: &[f32], indices: &[u32], faces: &[f32]) -> (Colored, Colored) {
    let corners = positions.as_chunks::<3>().0;
    let faces = faces.as_chunks::<9>().0;
    let mut mesh = (Vec::with_capacity((indices.len() + faces.len() * 3) * 3), Vec::new());
    let triangles =
        indices.as_chunks::<3>().0.iter().filter(|t| t.iter().all(|&v| (v as usize) < corners.len()));
    for t in triangles {
        for &v in t {
            mesh.0.extend_from_slice(&corners[v as usize]);
            mesh.1.extend_from_slice(&PLAIN_COLOR);
        }
    }
    for f in faces {
        mesh.0.extend_from_slice(f);
        mesh.1.extend(std::iter::repeat_n(OVERLAP_COLOR, 3).flatten());
    }
    let corner = |f: &[f32; 9], k: usize| {
        DVec3::new(f64::from(f[3 * k]), f64::from(f[3 * k + 1]), f64::from(f[3 * k + 2]))
    };
    let edges = faces.iter().flat_map(|f| (0..3).map(move |e| (corner(f, e), corner(f, (e + 1) % 3))));
    (mesh, line_list(edges, OVERLAP_COLOR))
}

/// Line segments as a line list (two xyz f32 corners a segment) and their colour.
pub fn line_list(segments: impl IntoIterator<Item = (DVec3, DVec3)>, color: [u8; 4]) -> Colored {
    let (mut positions, mut colors) = (Vec::new(), Vec::new());
    for (a, b) in segments {
        for p in [a, b] {
            positions.extend_from_slice(&[p.x as f32, p.y as f32, p.z as f32]);
            colors.extend_from_slice(&color);
        }
    }
    (positions, colors)
}

/// Each closed polygon's edges (the last corner back to the first).
pub fn outline_edges(polygons: &[Vec<DVec3>]) -> Vec<(DVec3, DVec3)> {
    polygons
        .iter()
        .filter(|p| p.len() >= 2)
        .flat_map(|p| (0..p.len()).map(move |i| (p[i], p[(i + 1) % p.len()])))
        .collect()
}

/// Lower and upper corner of `xyz` f32 triples; `None` for no points or non-finite values.
pub fn bounds_f32(positions: &[f32]) -> Option<([f32; 3], [f32; 3])> {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut any = false;
    for p in positions.as_chunks::<3>().0 {
        if !p.iter().all(|v| v.is_finite()) {
            continue;
        }
        any = true;
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    any.then_some((lo, hi))
}

/// The level's brushes as the walkthrough collides with them: every side's three map
/// points (9 numbers a side, as the .map writes them) and the side count of each
/// brush, hull included. [`walk_tree`] rebuilds the tree from them on the page's thread.
pub fn walk_sides(level: &Level) -> (Vec<f64>, Vec<u32>) {
    let sides: usize = level.brushes.iter().map(|b| b.sides.len()).sum();
    let mut points = Vec::with_capacity(sides * 9);
    let mut counts = Vec::with_capacity(level.brushes.len());
    for b in &level.brushes {
        counts.push(b.sides.len() as u32);
        for s in &b.sides {
            for p in s.points {
                points.extend_from_slice(&p.to_array());
            }
        }
    }
    (points, counts)
}

/// The tree of the brushes [`walk_sides`] flattened; `None` when the arrays do not
/// fit together (not 9 numbers a side, or more sides counted than given).
pub fn walk_tree(points: &[f64], counts: &[u32]) -> Option<BrushTree> {
    let sides = counts.iter().map(|&n| n as usize).sum::<usize>();
    if points.len() != sides * 9 {
        return None;
    }
    let side = |k: usize| {
        let p = |j: usize| {
            DVec3::new(points[k * 9 + j * 3], points[k * 9 + j * 3 + 1], points[k * 9 + j * 3 + 2])
        };
        [p(0), p(1), p(2)]
    };
    let mut first = 0usize;
    let brushes = counts.iter().map(|&n| {
        let range = first..first + n as usize;
        first += n as usize;
        range.map(side)
    });
    Some(BrushTree::from_sides(brushes))
}

/// Whether every index of `indices` points into `vertex_count` vertices and the list
/// is made of whole triangles.
pub fn indices_valid(indices: &[u32], vertex_count: usize) -> bool {
    indices.len().is_multiple_of(3) && indices.iter().all(|&i| (i as usize) < vertex_count)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_overlap_view_is_the_surface_in_grey_and_the_faces_in_red_with_outlines() {
        // A unit square in two triangles, one overlap face over the first.
        let positions = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
        let indices = [0, 1, 2, 0, 2, 3, 0, 2, 9]; // the last triangle names a missing corner
        let faces = [0.0, 0.0, 0.5, 1.0, 0.0, 0.5, 1.0, 1.0, 0.5];
        let ((p, c), (lines, line_colors)) = overlap_view(&positions, &indices, &faces);
        assert_eq!(p.len(), 9 * 3, "two surface triangles and the face, each corner its own");
        assert_eq!(&p[..9], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
        assert_eq!(&p[18..], &faces);
        assert_eq!(c.len(), 9 * 4);
        assert!(c[..24].chunks(4).all(|x| x == PLAIN_COLOR));
        assert!(c[24..].chunks(4).all(|x| x == OVERLAP_COLOR));
        assert_eq!(lines.len(), 3 * 2 * 3, "three edges of two corners");
        assert_eq!(&lines[..6], &[0.0, 0.0, 0.5, 1.0, 0.0, 0.5]);
        assert_eq!(&lines[12..], &[1.0, 1.0, 0.5, 0.0, 0.0, 0.5], "the last edge closes the face");
        assert!(line_colors.chunks(4).all(|x| x == OVERLAP_COLOR));
    }

    use super::*;

    #[test]
    fn chunks_keep_every_triangle_once_in_boxes_that_hold_them() {
        // A 40 x 25 grid of squares, two triangles each, plus one naming a missing corner.
        let (nx, ny) = (41u32, 26u32);
        let mut positions = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                positions.extend_from_slice(&[i as f32, j as f32, ((i * j) % 7) as f32 * 0.1]);
            }
        }
        let mut indices = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let v = j * nx + i;
                indices.extend_from_slice(&[v, v + 1, v + nx + 1, v, v + nx + 1, v + nx]);
            }
        }
        indices.extend_from_slice(&[0, 1, nx * ny]);
        let (out, chunks) = chunked(&positions, &indices, 64);
        assert_eq!(out.len(), 2000 * 3, "2,000 triangles kept, the broken one left out");
        let mut seen: Vec<[u32; 3]> = out.as_chunks::<3>().0.to_vec();
        let mut want: Vec<[u32; 3]> = indices.as_chunks::<3>().0[..2000].to_vec();
        seen.sort_unstable();
        want.sort_unstable();
        assert_eq!(seen, want, "each triangle once, its corners in their order");
        // 2,000 split in halves until at most 64: 32 chunks of 62 or 63.
        assert_eq!(chunks.len(), 32);
        assert!(chunks.iter().all(|c| (62 * 3..=63 * 3).contains(&c.count)));
        let mut next = 0;
        for c in &chunks {
            assert_eq!(c.first, next, "the chunks tile the index list in order");
            next += c.count;
            for &i in &out[c.first as usize..(c.first + c.count) as usize] {
                let p = &positions[i as usize * 3..i as usize * 3 + 3];
                assert!((0..3).all(|k| c.lo[k] <= p[k] && p[k] <= c.hi[k]));
            }
            // Neighbours: a chunk covers a compact patch, not a strip across the grid.
            assert!(c.hi[0] - c.lo[0] <= 11.0 && c.hi[1] - c.lo[1] <= 11.0, "{c:?}");
        }
        assert_eq!(chunked(&positions, &indices, 64), (out, chunks), "the same on every run");
    }

    #[test]
    #[cfg(not(target_arch = "wasm32"))]
    fn the_brush_view_draws_every_prism_of_the_pit_in_the_surface_s_frame() {
        use quarry_core::pipeline::{ConvertOptions, Input, convert};
        use quarry_core::reconstruct::Tolerance;
        let pit = quarry_core::demo::pit(&quarry_core::demo::PitOptions { grid: 8, ..Default::default() });
        let mut opts = ConvertOptions::default();
        opts.tolerance = Tolerance::None;
        let out =
            convert(&[Input::new("pit.xyz", pit)], &opts, &mut quarry_core::NoProgress).expect("converts");
        let origin = DVec3::from_array(out.stats.origin);
        let (corners, triangles, brushes) = brush_mesh(&out.level, origin, 0.0);
        assert_eq!(brushes, out.stats.prisms, "one brush drawn a prism, no hull");
        // A prism has five faces: two triangles and three quadrilaterals, 8 triangles
        // (a converged prism, its containing plane dropped, 4 faces and 6 triangles).
        let converged = out.stats.converged;
        assert_eq!(triangles.len(), 8 * brushes - 2 * converged, "{converged} converged");
        // Unshrunk, the prisms' tops are the surface: their corners are its vertices.
        let lo = out.surface.vertices.iter().fold(DVec3::INFINITY, |a, &b| a.min(b));
        let hi = out.surface.vertices.iter().fold(DVec3::NEG_INFINITY, |a, &b| a.max(b));
        // The bottoms lie an offset along the normals, their corners where the border
        // planes (bisectors between neighbours) meet it: a little further on a bend.
        let depth = out.stats.offset * 1.5;
        for c in &corners {
            assert!((lo - depth).cmple(*c).all() && c.cmple(hi + depth).all(), "{c} {lo} {hi} {depth}");
        }
        let on_surface =
            out.surface.vertices.iter().filter(|v| corners.iter().any(|c| c.distance(**v) < 1e-6)).count();
        assert_eq!(on_surface, out.surface.vertices.len(), "every surface vertex is a prism corner");
        // Shrunk, the same triangles, pulled in.
        let (shrunk, t2, b2) = brush_mesh(&out.level, origin, 0.2);
        assert_eq!((t2.len(), b2), (triangles.len(), brushes));
        assert!(shrunk.iter().all(|c| c.is_finite()));
    }

    #[test]
    #[cfg(not(target_arch = "wasm32"))]
    fn the_walkthrough_collides_with_the_brushes_the_level_writes() {
        use quarry_core::bsp::walk::{Intent, TICK, Walker};
        use quarry_core::pipeline::{ConvertOptions, Input, convert};
        let pit = quarry_core::demo::pit(&quarry_core::demo::PitOptions { grid: 12, ..Default::default() });
        let out =
            convert(&[Input::new("pit.xyz", pit)], &ConvertOptions::default(), &mut quarry_core::NoProgress)
                .expect("converts");
        let (points, counts) = walk_sides(&out.level);
        assert_eq!(counts.len(), out.stats.brushes, "every brush written, hull included");
        let tree = walk_tree(&points, &counts).expect("fits");
        assert_eq!(tree, BrushTree::new(&out.level.brushes), "the same tree as the core's own");
        assert!(walk_tree(&points[1..], &counts).is_none());
        assert!(walk_tree(&points, &[counts[0] + 1]).is_none());
        // The player lands on the pit and stands there.
        let start = quarry_core::bsp::player_start(&out.level).expect("a start");
        let mut w = Walker::new(&tree, start);
        for _ in 0..250 {
            w.advance(&tree, &Intent::default(), TICK);
        }
        assert!(w.player.ground.is_some() && w.player.is_clear(&tree), "{:?}", w.player);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn flatten() {
        let p = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(-1.5, 0.25, 1e3)];
        assert_eq!(positions_f32(&p), vec![1.0, 2.0, 3.0, -1.5, 0.25, 1000.0]);
        assert_eq!(indices_u32(&[[0, 1, 2], [2, 1, 3]]), vec![0, 1, 2, 2, 1, 3]);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn bounds_skip_nan() {
        let b = bounds_f32(&[0.0, 1.0, 2.0, f32::NAN, 0.0, 0.0, -1.0, 5.0, 3.0]);
        assert_eq!(b, Some(([-1.0, 1.0, 2.0], [0.0, 5.0, 3.0])));
        assert_eq!(bounds_f32(&[]), None);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn index_check() {
        assert!(indices_valid(&[0, 1, 2], 3));
        assert!(!indices_valid(&[0, 1, 3], 3));
        assert!(!indices_valid(&[0, 1], 3));
    }
}
