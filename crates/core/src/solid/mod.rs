//! Thin-surface solid -> BSP solid set (thesis 3.3): every triangle becomes a convex
//! brush (its face, three border planes along the averaged neighbour normals, and the
//! containing plane at the offset), the level is sealed by a structural hull, and
//! entities are placed where a player can stand.

mod border;
pub mod botclip;
pub mod botlayers;
mod compile;
mod extrude;
mod hull;
mod level;
mod merge;
pub mod overlap;
mod polygon;
pub mod reserve;
mod sanity;
mod units;

pub use border::{Limits, Opening};
pub use botclip::{BotClip, BotFloor};
pub use extrude::{Extrusion, extrude};
pub use hull::{HULL_THICKNESS, Sealed, box_brush, seal};
pub use level::{Brush, BrushSource, Entity, Level, MapUnits, Side, Surface};
pub use merge::MergeReport;
pub use overlap::{OverlapHandler, OverlapOptions, OverlapReport, Precalc};
pub use sanity::{BrushProblem, brush_faces, brush_vertices, check_brush, sanity_check};
pub use units::choose_units;

use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh};
use crate::reconstruct::{Length, Tolerance};
use crate::survey::Warning;
use serde::{Deserialize, Serialize};

/// Brush depth (`--offset`): absolute in file units, or `@x` times the mean edge length.
pub type Offset = Length;

impl Default for Length {
    fn default() -> Self {
        Length::Relative(SolidOptions::DEFAULT_OFFSET_FACTOR)
    }
}

/// Which side of the surface the brushes go.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SideChoice {
    /// Intrude an open surface (pit, terrain), extrude a closed one.
    #[default]
    Auto,
    /// Brushes below/inside the oriented surface: the sampled side stays open (open pits).
    Intrude,
    /// Brushes outside the oriented surface: the inside stays open (underground workings).
    Extrude,
}

/// The share of the brush depth by which merging coplanar triangles may stand a
/// polygon's face off its triangles: `tolerance` is capped at it.
pub const MERGE_DEPTH_SHARE: f64 = 0.25;

/// Options for [`build_level`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SolidOptions {
    /// Brush depth.
    pub offset: Offset,
    /// Intrude or extrude.
    pub side: SideChoice,
    /// Map units per file unit; `None`: [`SolidOptions::DEFAULT_SCALE`] or less so the level fits.
    pub scale: Option<f64>,
    /// Shortest edge kept, in map units (shorter edges are collapsed before extrusion).
    pub min_edge: f64,
    /// Thinnest brush accepted, in map units.
    pub min_thickness: f64,
    /// Offset-overlap detection and handling (thesis 3.3.4).
    pub overlap: OverlapOptions,
    /// Coplanar triangles within this distance of one plane become one brush
    /// (file units; `auto` from the median edge of the surface given).
    pub tolerance: Tolerance,
    /// Whether the bots get their own floor ([`botclip`]).
    pub bot_clip: BotClip,
}

impl SolidOptions {
    /// The thesis's default offset: a tenth of the mean edge length.
    pub const DEFAULT_OFFSET_FACTOR: f64 = 0.1;
    /// 32 map units per metre: a Quake III player (56 units) is 1.75 m tall.
    pub const DEFAULT_SCALE: f64 = 32.0;
    /// Edges shorter than this many map units are collapsed (q3map2 welds under 0.1).
    pub const DEFAULT_MIN_EDGE: f64 = 0.25;
    /// Brushes thinner than this many map units are rebuilt as straight prisms.
    pub const DEFAULT_MIN_THICKNESS: f64 = 0.25;
}

impl Default for SolidOptions {
    fn default() -> Self {
        SolidOptions {
            offset: Offset::default(),
            side: SideChoice::Auto,
            scale: None,
            min_edge: Self::DEFAULT_MIN_EDGE,
            min_thickness: Self::DEFAULT_MIN_THICKNESS,
            overlap: OverlapOptions::default(),
            tolerance: Tolerance::Auto,
            bot_clip: BotClip::default(),
        }
    }
}

/// Why no level could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolidError {
    /// Nothing to extrude.
    #[error(
        "the surface has no triangles (left): every one was degenerate, or a sliver narrower than the shortest edge kept"
    )]
    Empty,
    /// The offset resolves to nothing usable (the setting `offset` must be larger).
    #[error("the offset {offset} gives a brush depth of {} map units, under the minimum of {min}", Sig3(*.depth))]
    TooThin {
        /// As given.
        offset: Offset,
        /// In map units.
        depth: f64,
        /// Minimum.
        min: f64,
    },
    /// The level does not fit the engine's world (the setting `scale` must be at most `fit`).
    #[error(
        "at a scale of {scale} map units per file unit the level spans {span:.0} units, more than the world's {world:.0}; the largest scale that fits is {fit:.4}"
    )]
    TooLarge {
        /// Scale asked for.
        scale: f64,
        /// Span of the sealed level.
        span: f64,
        /// The world's size.
        world: f64,
        /// Largest scale that fits.
        fit: f64,
    },
    /// Fitting the level into the world makes it unplayable (the setting `scale`: give
    /// it explicitly, at most `fit`; or crop the survey, or split it into pieces).
    #[error(
        "the surface is {} file units across: fitting it into the +-65,536 world takes {} map units per file unit, \
         where a player (56 map units) would be {} file units tall; nothing was written: crop the survey to at most \
         {} file units across (what fits at 32 map units a file unit), split it into pieces, or give the scale \
         explicitly ({} or less) to write it anyway",
        Sig3(*.span), Sig3(*.fit), Sig3(*.player), Sig3(*.crop), Sig3(*.fit)
    )]
    Unplayable {
        /// The surface's longest side, file units.
        span: f64,
        /// The largest scale that fits.
        fit: f64,
        /// A player's height at that scale, file units.
        player: f64,
        /// The longest side that fits at the default scale, file units.
        crop: f64,
    },
    /// Brushes fail the sanity check: q3map2 would break or drop them.
    #[error("{}", insane_message(self))]
    Insane {
        /// Brushes of the level.
        brushes: usize,
        /// Brushes with at least one problem.
        failing: usize,
        /// Problems found.
        problems: usize,
        /// The first few, each naming its brush and what it comes from.
        first: Vec<String>,
    },
    /// The scale given is not a positive number (the setting `scale`).
    #[error("the scale must be a positive number, not {0}")]
    BadScale(f64),
    /// Prisms reach through to other faces and no handler was chosen, or it failed.
    #[error("{}", overlap_message(self))]
    Overlap {
        /// Overlap faces (after convergence propagation).
        faces: usize,
        /// Smallest distance between two faces of a pair, in file units.
        min_separation: f64,
        /// The offset, in file units.
        offset: f64,
        /// The handler that could not resolve them (`None`: none was chosen).
        handler: Option<OverlapHandler>,
        /// With `--precalc`: the largest offset that needs no handling, in file units.
        largest_offset: Option<f64>,
        /// The first few overlap faces (triangles of the surface as extruded).
        first: Vec<u32>,
        /// Overlap faces the handler was given (equal to `faces` without a handler).
        found: usize,
        /// Where the first few are (their centroids, survey coordinates).
        at: Vec<[f64; 3]>,
    },
}

fn insane_message(e: &SolidError) -> String {
    let SolidError::Insane { brushes, failing, problems, first } = e else { return String::new() };
    let more = if *failing > first.len() { "; ..." } else { "" };
    format!(
        "{failing} of {brushes} brushes fail the sanity check ({problems} problems), so the level was not written: {}{more}",
        first.join("; ")
    )
}

fn overlap_message(e: &SolidError) -> String {
    let SolidError::Overlap { faces, min_separation, offset, handler, largest_offset, first, found, at } = e
    else {
        return String::new();
    };
    let first: Vec<String> = first.iter().map(|f| f.to_string()).collect();
    let more = if *faces > first.len() { ", ..." } else { "" };
    let smaller = match largest_offset {
        Some(l) => format!("an --offset below {l:.4} (the narrowest channel, from --precalc)"),
        None => "a smaller --offset (--precalc finds the largest that needs no fixing)".to_string(),
    };
    match handler {
        None => format!(
            "Found {faces} overlap faces. (Minimum separation: {min_separation:.4}); the brushes of these faces \
             ({}{more}) reach through other faces at offset {offset:.4}; nothing was written (--overlap none): \
             choose a handler with --overlap deform|dynamicoffset|merge|any, or {smaller}",
            first.join(", ")
        ),
        Some(h) => {
            let at: Vec<String> = at.iter().map(|[x, y, z]| format!("({x:.2}, {y:.2}, {z:.2})")).collect();
            format!(
                "Found {found} overlap faces; --overlap {h} and thinning their prisms down to the thinnest brush \
                 left {faces} of them reaching more than {} map units (what q3map2 keeps) through other faces \
                 (minimum separation {min_separation:.4}, offset {offset:.4}): faces {} at {}{more}; nothing was \
                 written: try {smaller}, another --overlap handler, or a coarser surface there",
                crate::geom::Q3_WELD,
                first.join(", "),
                at.join(", ")
            )
        }
    }
}

/// The sanity check's verdict on a level: how many brushes fail and the first five
/// problems, each with what the brush was made from.
fn insane(level: &Level, problems: &[BrushProblem]) -> SolidError {
    let mut failing: Vec<usize> = problems.iter().map(|p| p.brush).collect();
    failing.dedup();
    let first = problems
        .iter()
        .take(5)
        .map(|p| {
            let from = match level.brushes.get(p.brush).map(|b| b.source) {
                Some(BrushSource::Triangle(t)) => format!(" (the prism of surface triangle {t})"),
                Some(_) => " (of the hull)".to_string(),
                None => String::new(),
            };
            format!("{p}{from}")
        })
        .collect();
    SolidError::Insane {
        brushes: level.brushes.len(),
        failing: failing.len(),
        problems: problems.len(),
        first,
    }
}

/// A number to three significant digits, never in exponent form (for messages).
struct Sig3(f64);

impl std::fmt::Display for Sig3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let decimals = (2 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
        let text = format!("{x:.decimals$}");
        let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { &text };
        f.write_str(text)
    }
}

/// A built level and what was done to build it.
#[derive(Clone, Debug)]
pub struct Built {
    /// The level.
    pub level: Level,
    /// How the bots' floor was made (its brushes are `level.bot_clip`), if there is one.
    pub bot_floor: Option<BotFloor>,
    /// Brushes of the surface: one prism per surviving triangle, or after the merge
    /// the polygons and the prisms left.
    pub prisms: usize,
    /// What merging coplanar triangles did (`None`: no tolerance), lengths in file units.
    pub merge: Option<MergeReport>,
    /// Prisms whose containing plane was dropped because the border planes converge first.
    pub converged: usize,
    /// Brush depth in file units.
    pub offset: f64,
    /// Intruded (true) or extruded.
    pub intruded: bool,
    /// Offset overlap found and handled, lengths in file units (volumes in file units cubed).
    pub overlap: OverlapReport,
    /// The exterior medial balls (`--precalc`), lengths in file units.
    pub precalc: Option<Precalc>,
    /// The surface as extruded, when overlap handling changed it (file units relative
    /// to the origin given, oriented like the input surface).
    pub altered_surface: Option<Mesh>,
    /// The overlap faces detection found (before propagation and handling): each
    /// triangle's corners in file units relative to the origin given.
    pub overlap_faces: Vec<[DVec3; 3]>,
    /// The limits of the playable space for the leak search (map units): the
    /// surface's openings and the curtain under an open surface's rim.
    pub limits: Limits,
    /// Recoverable problems.
    pub warnings: Vec<Warning>,
}

/// The median length of the surface's edges (inner edges once), in its units.
pub fn median_edge(mesh: &Mesh) -> f64 {
    let mut lengths: Vec<f64> = Vec::with_capacity(mesh.triangles.len() * 3 / 2 + 1);
    for t in &mesh.triangles {
        for e in 0..3 {
            // Inner edges go both ways: the one from the lower vertex counts.
            let (a, b) = (t[e], t[(e + 1) % 3]);
            if a < b {
                lengths.push(mesh.vertices[a as usize].distance(mesh.vertices[b as usize]));
            }
        }
    }
    if lengths.is_empty() {
        return 0.0;
    }
    let mid = lengths.len() / 2;
    *lengths.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Oriented surface (file units, relative to `origin`) -> sealed level in map units.
///
/// # Errors
/// An empty surface, an offset too thin for the engine, or a level too large for
/// its world at the scale asked for.
pub fn build_level(surface: &Mesh, origin: DVec3, opts: &SolidOptions) -> Result<Built, SolidError> {
    if surface.triangles.is_empty() {
        return Err(SolidError::Empty);
    }
    let mut warnings = Vec::new();
    let mut adj = Adjacency::new(surface);
    let open = adj.border_edges > 0;
    let intrude = match opts.side {
        SideChoice::Auto => open,
        SideChoice::Intrude => true,
        SideChoice::Extrude => false,
    };
    let depth_file = opts.offset.resolve(surface.mean_edge_length());
    let bounds = surface.bounds();
    let units = choose_units(&bounds, depth_file, intrude, opts.scale, origin)?;
    warnings.extend(units::playability(&units, opts.scale, bounds.size().max_element()));
    let depth = depth_file * units.scale;
    if depth.partial_cmp(&opts.min_thickness).is_none_or(|o| o == std::cmp::Ordering::Less) {
        return Err(SolidError::TooThin { offset: opts.offset, depth, min: opts.min_thickness });
    }
    // To map units; extruded surfaces are seen from inside, so flip them: the visible
    // side is then always the front and brushes always go behind it.
    let center = DVec3::from_array(units.origin) - origin;
    let mut mesh = Mesh::new(
        surface.vertices.iter().map(|p| (*p - center) * units.scale).collect(),
        surface.triangles.clone(),
    );
    if !intrude {
        // Reverse every triangle: corners (a, c, b), so edges 0 and 2 trade places.
        mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        adj.neighbours.iter_mut().for_each(|n| n.swap(0, 2));
    }
    let collapsed = units::collapse_short_edges(&mut mesh, opts.min_edge);
    let slivers = units::drop_slivers(&mut mesh, opts.min_edge);
    if collapsed + slivers > 0 {
        adj = Adjacency::new(&mesh);
    }
    if collapsed > 0 {
        warnings.push(Warning::new(
            "solid",
            format!(
                "collapsed {collapsed} edges shorter than {} map units (q3map2 welds windings closer than 0.1)",
                opts.min_edge
            ),
        ));
    }
    if slivers > 0 {
        warnings.push(Warning::new(
            "solid",
            format!(
                "dropped {slivers} sliver triangles narrower than {} map units (q3map2 would weld their brushes flat)",
                opts.min_edge
            ),
        ));
    }
    if mesh.triangles.is_empty() {
        return Err(SolidError::Empty);
    }
    let precalc = opts.overlap.precalc.then(|| {
        overlap::precalc(&mesh, depth, &overlap::PrecalcOptions::default())
            .in_units(1.0 / units.scale, center)
    });
    let work = overlap::Work::new(mesh, adj, depth, opts.min_thickness, opts.overlap.touch);
    let survey = DVec3::from_array(units.origin);
    let resolved = overlap::resolve(work, &opts.overlap).map_err(|u| SolidError::Overlap {
        faces: u.faces,
        min_separation: u.min_separation / units.scale,
        offset: depth_file,
        handler: u.handler,
        largest_offset: precalc.as_ref().and_then(Precalc::largest_offset),
        first: u.first,
        found: u.found,
        at: u.at.iter().map(|p| (*p / units.scale + survey).to_array()).collect(),
    })?;
    // Coplanar triangles into polygon brushes, after overlap handling (which works on
    // per-triangle prisms) and on the prisms it left as they were.
    // A polygon's face may stand off its triangles by the tolerance; a neighbour's
    // brush only meets it while that stays well inside the brush depth (past the depth
    // the brushes part and the surface has a hole a player falls through), so merging
    // takes at most a quarter of the depth.
    let tolerance = opts.tolerance.resolve(median_edge(surface)).map(|t| t * units.scale);
    let most = depth * MERGE_DEPTH_SHARE;
    if let Some(t) = tolerance
        && t > most
    {
        warnings.push(Warning::new(
            "solid",
            format!(
                "merging coplanar triangles within {:.4} instead of {:.4} (a quarter of the brush depth {:.4}), so neighbouring brushes still meet; a larger offset lets more merge",
                most / units.scale,
                t / units.scale,
                depth_file
            ),
        ));
    }
    let merged =
        tolerance.map(|tol| merge::merge_resolved(&resolved.work, &resolved.extrusion, tol.min(most)));
    let (mesh, adj, ex) = (resolved.work.mesh, resolved.work.adj, resolved.extrusion);
    let overlap = resolved.report.in_units(1.0 / units.scale);
    warnings.extend(overlap.warnings());
    let overlap_faces: Vec<[DVec3; 3]> =
        resolved.found.iter().map(|t| t.map(|p| p / units.scale + center)).collect();
    let altered_surface = overlap.altered_surface().then(|| {
        let mut m = Mesh::new(
            mesh.vertices.iter().map(|p| *p / units.scale + center).collect(),
            mesh.triangles.clone(),
        );
        if !intrude {
            m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        }
        m
    });
    if ex.straightened > 0 {
        warnings.push(Warning::new(
            "solid",
            format!(
                "{} prisms at sharp folds or on slivers would have been thinner than {} units or fanned out across the level; they use straight border planes",
                ex.straightened, opts.min_thickness
            ),
        ));
    }
    let (mut brushes, merged) = match merged {
        Some(m) => (m.brushes, Some(m.report.in_units(1.0 / units.scale))),
        None => (ex.brushes, None),
    };
    let prisms = brushes.len();
    let sealed = seal(&mesh, depth, intrude);
    brushes.extend(sealed.brushes);
    let (problems, level_bounds) = sanity::inspect(&brushes);
    let mut worldspawn = vec![("message".to_string(), "Quarry level".to_string())];
    worldspawn.extend(sealed.worldspawn);
    worldspawn.extend(compile::compile_keys(&level_bounds, mesh.area(), prisms, intrude));
    let limits =
        border::limits(&mesh, &adj, intrude, level_bounds.min.z, level_bounds.max.z, depth + HULL_THICKNESS);
    // The bots' floor: a height field for a surface seen from above (intruded), floors in
    // layers with the rock between them filled for one seen from inside (extruded).
    let floor = opts
        .bot_clip
        .wanted(prisms)
        .then(|| {
            let inside = level_bounds.expanded(-HULL_THICKNESS);
            if intrude {
                botclip::bot_floor(&mesh, &inside)
            } else {
                botlayers::bot_layers(&mesh, &inside, !open, depth)
            }
        })
        .filter(|f| !f.brushes.is_empty());
    if opts.bot_clip == BotClip::On && floor.is_none() {
        warnings.push(Warning::new(
            "solid",
            "no bots' floor: no cell of the surface's plan is over upward-facing ground or in its air",
        ));
    }
    let bot_clip = floor.as_ref().map(|f| f.brushes.clone()).unwrap_or_default();
    // bspc's plane reserve (solid::reserve) for the surface's brushes bspc reads, in the
    // hull's floor slab (the slab whose top is lowest).
    let hull_floor = brushes
        .iter()
        .filter(|b| b.source == BrushSource::Hull)
        .map(|b| crate::geom::Aabb::from_points(&brush_vertices(b)))
        .min_by(|a, b| a.max.z.total_cmp(&b.max.z))
        .map(|slab| (slab.min, slab.max));
    // With a bots' floor the surface's brushes (128 or more, in the func_pendulum) bring
    // their planes to the .bsp, and every such corpus level builds today: no reserve.
    let reserve = hull_floor.filter(|_| bot_clip.is_empty()).map(|slab| {
        let ground: Vec<&Brush> = brushes.iter().filter(|b| b.source.is_surface()).collect();
        let walls: Vec<&Brush> = brushes.iter().filter(|b| b.source == BrushSource::Hull).collect();
        reserve::reserve(&brushes, &ground, &walls, slab)
    });
    if let Some(r) = &reserve
        && !r.brushes.is_empty()
    {
        brushes.extend(r.brushes.iter().cloned());
    }
    let level =
        Level { brushes, worldspawn, entities: sealed.entities, units, bounds: level_bounds, bot_clip };
    if !problems.is_empty() {
        return Err(insane(&level, &problems));
    }
    Ok(Built {
        level,
        bot_floor: floor.map(|mut f| {
            f.brushes.clear();
            f
        }),
        prisms,
        merge: merged,
        converged: ex.converged,
        offset: depth_file,
        intruded: intrude,
        overlap,
        precalc,
        altered_surface,
        overlap_faces,
        limits,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Aabb;

    #[test]
    fn a_box_has_six_rectangular_faces_wound_outwards() {
        let b = box_brush(DVec3::ZERO, DVec3::new(2.0, 3.0, 4.0), [Surface::Hidden; 6], false);
        let faces = brush_faces(&b);
        assert_eq!(faces.len(), 6);
        let centre = DVec3::new(1.0, 1.5, 2.0);
        let mut area = 0.0;
        for (side, corners) in &faces {
            assert_eq!(corners.len(), 4, "side {side}");
            // Counter-clockwise seen from outside: every fan triangle's normal points out.
            for k in 1..corners.len() - 1 {
                let n = (corners[k] - corners[0]).cross(corners[k + 1] - corners[0]);
                assert!(n.dot(corners[0] - centre) > 0.0, "side {side} faces out");
                area += n.length() / 2.0;
            }
        }
        assert!((area - 2.0 * (6.0 + 8.0 + 12.0)).abs() < 1e-9, "{area}");
    }

    /// A level with a brush of three sides and one past the world's edge is refused,
    /// naming how many fail and the first offenders with what they were made from.
    #[test]
    fn brushes_that_fail_the_sanity_check_refuse_the_level() {
        let s = |p: [f64; 9]| Side {
            points: [
                DVec3::new(p[0], p[1], p[2]),
                DVec3::new(p[3], p[4], p[5]),
                DVec3::new(p[6], p[7], p[8]),
            ],
            surface: Surface::Hidden,
        };
        let flat = Brush {
            sides: vec![
                s([0., 0., 0., 0., 1., 0., 1., 0., 0.]),
                s([0., 0., 0., 1., 0., 0., 0., 0., 1.]),
                s([0., 0., 0., 0., 0., 1., 0., 1., 0.]),
            ],
            detail: true,
            source: BrushSource::Triangle(7),
        };
        let far = box_brush(
            DVec3::new(70_000.0, 0.0, 0.0),
            DVec3::new(70_100.0, 100.0, 100.0),
            [Surface::Hidden; 6],
            false,
        );
        let fine = box_brush(DVec3::ZERO, DVec3::splat(64.0), [Surface::Hidden; 6], false);
        let level = Level {
            brushes: vec![fine, flat, far],
            worldspawn: Vec::new(),
            entities: Vec::new(),
            units: MapUnits { origin: [0.0; 3], scale: 32.0 },
            bounds: Aabb::EMPTY,
            bot_clip: Vec::new(),
        };
        let problems = sanity_check(&level);
        let e = insane(&level, &problems);
        let SolidError::Insane { brushes, failing, problems: n, first } = &e else { panic!("{e:?}") };
        assert_eq!((*brushes, *failing), (3, 2));
        assert_eq!(*n, problems.len());
        assert!(*n > 4, "{problems:?}");
        assert_eq!(first[0], "brush 1: 3 sides (at least 4 needed) (the prism of surface triangle 7)");
        assert!(
            first[1].starts_with("brush 2: corner ")
                && first[1].ends_with("outside the +-65536 world (of the hull)"),
            "{}",
            first[1]
        );
        let text = e.to_string();
        assert!(text.starts_with("2 of 3 brushes fail the sanity check ("), "{text}");
        assert!(text.contains("so the level was not written: brush 1: 3 sides"), "{text}");
    }
}
