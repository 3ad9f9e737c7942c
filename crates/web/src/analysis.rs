//! The engineer's geometry of the last conversion, on demand (the page asks when the
//! user picks the skeleton, regions or portals view): the survey surface's skeleton
//! and regions as `quarry geometryinfo` computes them ([`quarry_core::analyse::skeleton`],
//! on the surface before simplification), and what the view draws of them. Pure Rust:
//! the worker's wrapper converts to typed arrays, the tests run it natively.

use crate::buffers::{
    PORTAL_COLOR, SKELETON_COLOR, colored_triangles, line_list, outline_edges, region_color,
};
use crate::report::{Table, tables};
use quarry_core::DVec3;
use quarry_core::analyse::skeleton::{Skeleton, Step, skeleton};
use quarry_core::analyse::thresholds::RegionKind;
use quarry_core::analyse::{GeometryReport, SkeletonReport};
use quarry_core::mesh::Mesh;

/// Why a surface has no skeleton view, in the page's words.
pub const NEEDS_CLOSED: &str = "The skeleton, regions and portals need a closed surface (underground workings, \
     a body): this survey's surface is open, so its report has the area and dimensions only. Convert a closed \
     survey, or set Method to closed under Settings.";

/// What the page shows of a skeleton.
#[derive(Clone, Debug, Default)]
pub struct Views {
    /// The report's skeleton section (as `geometryinfo --json` gives it).
    pub report: SkeletonReport,
    /// The skeleton and regions sections of the report, for the page's table.
    pub tables: Vec<Table>,
    /// The skeleton's segments as a line list (xyz f32, the surface's frame) and colours.
    pub skeleton: (Vec<f32>, Vec<u8>),
    /// The refined surface, each triangle its own corners coloured by its region.
    pub regions: (Vec<f32>, Vec<u8>),
    /// The portals' outlines as a line list and colours.
    pub portals: (Vec<f32>, Vec<u8>),
}

/// The skeleton views of `closed` (relative to `origin`); `step` names each step as it
/// starts. The report's section is `geometryinfo`'s for the same surface.
///
/// # Errors
/// The core's message when the surface has no tetrahedra or encloses nothing.
pub fn views(closed: &Mesh, origin: DVec3, step: &mut dyn FnMut(Step)) -> Result<Views, String> {
    let k = skeleton(closed, origin, step).map_err(|e| e.to_string())?;
    Ok(views_of(&k))
}

/// [`views`] of a skeleton computed already.
pub fn views_of(k: &Skeleton) -> Views {
    let report = k.report();
    let sections = GeometryReport { skeleton: Some(report.clone()), ..GeometryReport::default() };
    // Only the skeleton's own sections: the statistics block is on the page already.
    let tables: Vec<Table> = tables(&sections)
        .into_iter()
        .filter(|t| t.title == "Skeleton and regions" || t.title == "Regions")
        .collect();
    let nodes = &k.rmat.nodes;
    let skeleton = line_list(
        k.rmat.segments.iter().map(|s| (nodes[s.from as usize].position, nodes[s.to as usize].position)),
        SKELETON_COLOR,
    );
    let th = &k.thresholds;
    let color_of = |r: u32| match th.regions.get(r as usize).map(|g| g.kind) {
        Some(RegionKind::Junction(_)) => region_color(true, r),
        _ => region_color(false, r),
    };
    let regions = colored_triangles(&k.tets.points, &k.tets.surface, |t| {
        th.surface_regions.get(t).map_or([128, 128, 128, 255], |&r| color_of(r))
    });
    let outlines: Vec<Vec<DVec3>> = th.portals.iter().map(|p| p.section.polygon.clone()).collect();
    let portals = line_list(outline_edges(&outlines), PORTAL_COLOR);
    Views { report, tables, skeleton, regions, portals }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quarry_core::NoProgress;
    use quarry_core::pipeline::{self, ConvertOptions, Input, MeshSource};
    use quarry_core::reconstruct::Method;

    /// The page's skeleton of a conversion is `geometryinfo`'s: the same surface (the
    /// survey surface before simplification), the same figures to the last bit.
    #[test]
    fn the_page_s_skeleton_is_geometryinfo_s() {
        // A small generated mine: three levels, a shaft, ramps.
        let xyz = quarry_core::demo::tunnels(&quarry_core::demo::TunnelOptions::with_points(3_000));
        let input = Input::new("mine.xyz", xyz);
        let out =
            pipeline::convert(std::slice::from_ref(&input), &ConvertOptions::default(), &mut NoProgress)
                .expect("converts");
        assert!(out.stats.simplified.is_some(), "the level's surface was simplified");
        let closed = out.closed_surface.as_ref().expect("the survey surface is closed and kept");
        assert_eq!(closed.triangles.len(), out.stats.geometry.faces, "before simplification");
        let mut steps = Vec::new();
        let v = views(closed, DVec3::from_array(out.stats.origin), &mut |s| steps.push(s)).expect("skeleton");
        assert_eq!(steps, Step::ALL);

        // geometryinfo's path: points reconstructed as points2tss would, then measured.
        let mut opts = ConvertOptions::default();
        opts.mesh = MeshSource::Delaunay;
        let surveys = pipeline::read_all(&[input], &mut NoProgress).expect("reads");
        let made = pipeline::surface(&surveys, &opts, &mut NoProgress, &mut Vec::new()).expect("surface");
        assert_eq!(made.method.map(|m| m.method), Some(Method::Closed));
        let cli = skeleton(&made.mesh, made.cloud.origin, &mut |_| {}).expect("skeleton").report();
        assert_eq!(v.report, cli, "the page's figures are geometryinfo's");

        let r = &v.report;
        eprintln!(
            "{} junctions, {} segments, {} regions, {} portals, volume {:.1}, {} tetrahedra",
            r.junctions,
            r.segments,
            r.regions.len(),
            r.portals,
            r.volume,
            r.tetrahedra
        );
        assert!(r.junctions >= 5 && r.segments >= 15, "{r:?}");
        let sum: f64 = r.regions.iter().map(|g| g.volume).sum();
        assert!((sum - r.volume).abs() < 1e-6 * r.volume, "the regions sum to the volume");
        let volume = out.stats.geometry.volume.expect("closed");
        assert!((r.volume / volume - 1.0).abs() < 1e-3, "tetrahedra {} vs surface {volume}", r.volume);
        // The views: one line a segment, every refined triangle coloured, the portals'
        // outlines closed (as many edges as corners).
        assert_eq!(v.skeleton.0.len(), r.segments * 6);
        assert_eq!(v.skeleton.1.len(), r.segments * 8);
        assert_eq!(v.regions.0.len() / 9, v.regions.1.len() / 12);
        let colours: std::collections::BTreeSet<[u8; 4]> =
            v.regions.1.as_chunks::<4>().0.iter().copied().collect();
        assert!(
            colours.len() > r.regions.len() / 2,
            "{} colours for {} regions",
            colours.len(),
            r.regions.len()
        );
        assert!(v.portals.0.len() >= r.portals * 18, "at least three edges a portal");
        assert_eq!(v.tables[0].title, "Skeleton and regions");
        assert!(v.tables[0].rows.iter().any(|(k, x)| k == "Junctions" && *x == r.junctions.to_string()));
        assert_eq!(v.tables[1].rows.len(), r.regions.len());
    }
}
