//! Offset overlap (thesis 3.3.4): in narrow places a prism can reach through to
//! another part of the surface. Detection finds every such pair of faces with a
//! triangle BVH; convergence propagation prevents it at sharp features; a chosen
//! handler (deform, dynamic offset, merge, or whichever changes least) resolves the
//! rest, each run re-extruded and re-checked until clear ("Starting over...").

mod detect;
mod handlers;
mod merge;
mod precalc;

pub use detect::{Pair, detect, min_separation, overlap_faces};
pub use precalc::{Precalc, PrecalcOptions, precalc};

use super::extrude::{Extrusion, extrude_to, reextrude};
use crate::geom::Aabb;
use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};
use crate::spatial::TriangleBvh;
use crate::survey::Warning;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::ControlFlow;
use std::str::FromStr;

/// How offset-overlap faces are resolved (`--overlap`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OverlapHandler {
    /// Move the overlap faces along their normals until their prisms are clear.
    Deform,
    /// Shorten the overlap faces' prisms (the containing face stays parallel).
    #[serde(rename = "dynamicoffset")]
    DynamicOffset,
    /// Join the faces across the channel: delete both patches and zip their borders
    /// together with a tube.
    Merge,
    /// Try the three and keep the one that changes the level least.
    Any,
}

impl OverlapHandler {
    /// The three handlers `Any` chooses from, in the order ties are broken.
    pub const CHOICES: [OverlapHandler; 3] =
        [OverlapHandler::Deform, OverlapHandler::DynamicOffset, OverlapHandler::Merge];

    /// The name used on the command line and in the URL.
    pub fn name(self) -> &'static str {
        match self {
            OverlapHandler::Deform => "deform",
            OverlapHandler::DynamicOffset => "dynamicoffset",
            OverlapHandler::Merge => "merge",
            OverlapHandler::Any => "any",
        }
    }
}

impl fmt::Display for OverlapHandler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for OverlapHandler {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "deform" => Ok(OverlapHandler::Deform),
            "dynamicoffset" => Ok(OverlapHandler::DynamicOffset),
            "merge" => Ok(OverlapHandler::Merge),
            "any" => Ok(OverlapHandler::Any),
            _ => Err(format!("'{s}' is not an overlap handler: use deform, dynamicoffset, merge or any")),
        }
    }
}

/// `--overlap` as written: a handler's name, or `none` (refuse, as the thesis does).
///
/// # Errors
/// A word that names no handler.
pub fn parse_choice(s: &str) -> Result<Option<OverlapHandler>, String> {
    if s.trim().eq_ignore_ascii_case("none") { Ok(None) } else { s.parse().map(Some) }
}

/// The name of a choice of handler (`none` for none).
pub fn choice_name(h: Option<OverlapHandler>) -> &'static str {
    h.map_or("none", OverlapHandler::name)
}

/// Serde for `Option<OverlapHandler>` as the URL writes it: `none` or a handler's name
/// (`null` is read as `none` too).
pub mod serde_choice {
    use super::{OverlapHandler, choice_name, parse_choice};
    use serde::{Deserialize, Deserializer, Serializer};

    /// As `none` or the handler's name.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(h: &Option<OverlapHandler>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(choice_name(*h))
    }

    /// The words taken, in the order a form lists them.
    pub const WORDS: [&str; 5] = ["none", "deform", "dynamicoffset", "merge", "any"];

    /// From `none`, a handler's name, or `null`.
    ///
    /// # Errors
    /// A word that names no handler (serde's "unknown variant", listing [`WORDS`]).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<OverlapHandler>, D::Error> {
        match Option::<String>::deserialize(d)? {
            None => Ok(None),
            Some(s) => parse_choice(&s).map_err(|_| serde::de::Error::unknown_variant(&s, &WORDS)),
        }
    }
}

/// Options of offset-overlap detection and handling.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct OverlapOptions {
    /// How to resolve overlap faces; `None` (`--overlap none`): refuse to build the
    /// level when there is any, as the thesis does.
    pub handler: Option<OverlapHandler>,
    /// Convergence propagation: prisms next to a converged one (a sharp feature) take
    /// the depth it implies when they reach too far.
    pub propagate: bool,
    /// Run the exterior medial balls before extruding (`--precalc`).
    pub precalc: bool,
    /// A face must reach this far into a prism (map units, after the scale) to count as
    /// crossing it: some point of the face lies deeper than this behind every side of
    /// the brush. A shallower penetration is within q3map2's weld, which the engine
    /// never shows, so it is no overlap.
    pub touch: f64,
    /// Re-extrusions a handler may take before it gives up.
    pub max_rounds: usize,
}

impl OverlapOptions {
    /// The rule of what counts: q3map2 welds windings closer than 0.1 map unit, so a
    /// face reaching less than that into a brush (in map units, after the scale)
    /// reaches through nothing the engine can show and is not an overlap.
    pub const DEFAULT_TOUCH: f64 = crate::geom::Q3_WELD;
    /// The handler by default: whichever changes the level least; what none clears is
    /// thinned down to the thinnest brush kept, and only what is left refuses the level.
    pub const DEFAULT_HANDLER: Option<OverlapHandler> = Some(OverlapHandler::Any);
    /// Rounds of handling before giving up.
    pub const DEFAULT_MAX_ROUNDS: usize = 12;
    /// Faces at most this many corner-sharing steps apart form a sharp feature (the
    /// overlap of a fold); farther apart they form a channel.
    pub const SHARP_RINGS: usize = 3;
}

impl Default for OverlapOptions {
    fn default() -> Self {
        OverlapOptions {
            handler: Self::DEFAULT_HANDLER,
            propagate: true,
            precalc: false,
            touch: Self::DEFAULT_TOUCH,
            max_rounds: Self::DEFAULT_MAX_ROUNDS,
        }
    }
}

/// What detection found and what handling did, in map units (the solid stage converts
/// lengths to file units before reporting).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct OverlapReport {
    /// Overlap faces found before convergence propagation.
    pub found_faces: usize,
    /// Overlap faces left after convergence propagation (what a handler had to fix).
    pub faces: usize,
    /// Pairs left after convergence propagation.
    pub pairs: usize,
    /// Smallest distance between the faces of a pair (of those `faces`).
    pub min_separation: f64,
    /// Prisms that took the depth implied by a converged neighbour.
    pub propagated: usize,
    /// The handler applied (the one chosen, for `any`).
    pub handler: Option<OverlapHandler>,
    /// For `any`: each handler's change (volume, map units cubed), `None` where it failed.
    pub evaluated: Vec<(OverlapHandler, Option<f64>)>,
    /// Re-extrusions the handler needed.
    pub rounds: usize,
    /// Volume of the level that changed (map units cubed).
    pub change: f64,
    /// Surface vertices moved (deform).
    pub moved_vertices: usize,
    /// Largest distance a vertex moved (deform).
    pub max_displacement: f64,
    /// Prisms given a shallower containing plane (dynamic offset, propagation).
    pub shortened: usize,
    /// Faces deleted (merge).
    pub removed_faces: usize,
    /// Faces added (merge).
    pub added_faces: usize,
    /// The handler chosen could not clear them all, so dynamic offsets stopping at
    /// this depth (map units) did (`handler` is then `dynamicoffset`).
    pub thinned: Option<f64>,
}

impl OverlapReport {
    /// Whether the visible surface was changed (deform, merge).
    pub fn altered_surface(&self) -> bool {
        self.moved_vertices > 0 || self.removed_faces > 0 || self.added_faces > 0
    }

    /// Lengths times `k` (volumes times `k` cubed): map units to file units.
    pub(crate) fn in_units(mut self, k: f64) -> OverlapReport {
        self.min_separation *= k;
        self.max_displacement *= k;
        self.change *= k * k * k;
        self.evaluated.iter_mut().for_each(|(_, c)| *c = c.map(|c| c * k * k * k));
        self
    }

    /// What was done, for the warnings list.
    pub(crate) fn warnings(&self) -> Vec<Warning> {
        let mut out = Vec::new();
        if self.propagated > 0 {
            out.push(Warning::new(
                "solid",
                format!(
                    "convergence propagation: {} prisms beside sharp folds take the depth their converged \
                     neighbours imply ({} overlap faces found before)",
                    self.propagated, self.found_faces
                ),
            ));
        }
        if let Some(h) = self.handler {
            let what = match h {
                OverlapHandler::Deform => format!(
                    "{} vertices moved along their normals by at most {:.4}",
                    self.moved_vertices, self.max_displacement
                ),
                OverlapHandler::DynamicOffset => {
                    format!("{} prisms given a shallower containing plane", self.shortened - self.propagated)
                }
                _ => format!(
                    "{} faces deleted and {} joining faces added across the channel",
                    self.removed_faces, self.added_faces
                ),
            };
            let how = if let Some(floor) = self.thinned {
                format!(
                    "{h} (the handler asked for could not clear them all: the prisms left were thinned, down to {floor:.2} map units at most)"
                )
            } else {
                h.to_string()
            };
            out.push(Warning::new(
                "solid",
                format!(
                    "offset overlap: {} overlap faces (minimum separation {:.4}) resolved by {how} in {} rounds: {what} \
                     (volume changed {:.4})",
                    self.faces, self.min_separation, self.rounds, self.change
                ),
            ));
        }
        out
    }
}

/// Why overlap could not be resolved (the solid stage words the error).
#[derive(Clone, Debug, PartialEq)]
pub struct Unresolved {
    /// The handler that failed, `None` when none was chosen.
    pub handler: Option<OverlapHandler>,
    /// Overlap faces (left).
    pub faces: usize,
    /// Their smallest separation (map units).
    pub min_separation: f64,
    /// The first few faces involved.
    pub first: Vec<u32>,
    /// Overlap faces the handler was given (before it ran).
    pub found: usize,
    /// Where the first few are: their centroids (map units).
    pub at: Vec<DVec3>,
}

fn centroid(mesh: &Mesh, f: u32) -> DVec3 {
    let [a, b, c] = mesh.corners(f as usize);
    (a + b + c) / 3.0
}

/// The surface being fixed, in map units, with its per-triangle containing depths.
#[derive(Clone, Debug)]
pub(crate) struct Work {
    pub mesh: Mesh,
    pub adj: Adjacency,
    /// Containing-plane depth per triangle (at most `depth`).
    pub depths: Vec<f64>,
    /// The offset in map units.
    pub depth: f64,
    pub min_thickness: f64,
    pub touch: f64,
    /// The mesh's triangles, for detection (rebuilt when the mesh changes).
    tris: TriangleBvh,
}

impl Work {
    pub fn new(mesh: Mesh, adj: Adjacency, depth: f64, min_thickness: f64, touch: f64) -> Work {
        let tris = TriangleBvh::new(&mesh);
        Work { depths: vec![depth; mesh.triangles.len()], mesh, adj, depth, min_thickness, touch, tris }
    }

    pub fn extrude(&self) -> Extrusion {
        let shortened = self.depths.iter().any(|&d| d < self.depth);
        extrude_to(
            &self.mesh,
            &self.adj,
            self.depth,
            shortened.then_some(&self.depths[..]),
            self.min_thickness,
        )
    }

    pub fn detect(&self, ex: &Extrusion) -> Vec<Pair> {
        detect::detect_owners(&self.mesh, &self.tris, ex, self.touch, None)
    }

    /// [`Work::detect`] with another `touch` (negative: faces that come that near a
    /// prism count too).
    pub fn detect_touching(&self, ex: &Extrusion, touch: f64) -> Vec<Pair> {
        detect::detect_owners(&self.mesh, &self.tris, ex, touch, None)
    }

    /// After the mesh's vertices or triangles changed: the tree follows.
    pub fn mesh_changed(&mut self) {
        self.tris = TriangleBvh::new(&self.mesh);
    }

    /// Replace the pairs of `owners` (sorted, each once) by a fresh look at their prisms.
    fn redetect(&self, ex: &Extrusion, pairs: &mut Vec<Pair>, owners: &[u32]) {
        pairs.retain(|p| owners.binary_search(&p.owner).is_err());
        pairs.extend(detect::detect_owners(&self.mesh, &self.tris, ex, self.touch, Some(owners)));
        pairs.sort_by(|a, b| a.owner.cmp(&b.owner).then(a.other.cmp(&b.other)));
    }

    /// After the depths of `changed` triangles (sorted, each once) changed: rebuild
    /// their prisms and their pairs only (no other prism or face moved).
    pub fn depths_changed(&self, ex: &mut Extrusion, pairs: &mut Vec<Pair>, changed: &[u32]) {
        let brush_of = self.brush_of(ex);
        reextrude(
            &self.mesh,
            &self.adj,
            (self.depth, &self.depths),
            self.min_thickness,
            ex,
            &brush_of,
            changed,
        );
        self.redetect(ex, pairs, changed);
    }

    /// After the faces `moved` changed shape (their old boxes given): every prism that
    /// may have reached them, before or after, is looked at again.
    pub fn faces_moved(&self, ex: &Extrusion, pairs: &mut Vec<Pair>, moved: &[(u32, Aabb)]) {
        let reach = 2.0 * self.depth + self.touch;
        let mut owners = Vec::new();
        for &(f, old) in moved {
            let new = Aabb::from_points(&self.mesh.corners(f as usize));
            let _ = self.tris.overlapping(&new.union(&old).expanded(reach), |t| {
                owners.push(t);
                ControlFlow::Continue(())
            });
        }
        owners.sort_unstable();
        owners.dedup();
        self.redetect(ex, pairs, &owners);
    }

    /// Per triangle, the index of its brush in `ex` (`u32::MAX` for none).
    pub fn brush_of(&self, ex: &Extrusion) -> Vec<u32> {
        let mut of = vec![u32::MAX; self.mesh.triangles.len()];
        for (i, b) in ex.brushes.iter().enumerate() {
            if let crate::solid::BrushSource::Triangle(t) = b.source {
                of[t as usize] = i as u32;
            }
        }
        of
    }

    /// How deep the prism of triangle `t` reaches (its apex when converged).
    pub fn reach(&self, ex: &Extrusion, brush_of: &[u32], t: usize) -> f64 {
        match brush_of[t] {
            u32::MAX => 0.0,
            b => ex.converged_at[b as usize].unwrap_or(self.depths[t]),
        }
    }
}

/// Faces by corner: which faces lie within a few corner-sharing steps of another.
pub(crate) struct Rings {
    start: Vec<u32>,
    faces: Vec<u32>,
    stamp: Vec<u32>,
    round: u32,
}

impl Rings {
    pub fn new(mesh: &Mesh) -> Rings {
        let mut start = vec![0u32; mesh.vertices.len() + 1];
        for t in &mesh.triangles {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..mesh.vertices.len() {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut faces = vec![0u32; 3 * mesh.triangles.len()];
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                faces[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        Rings { start, faces, stamp: vec![0; mesh.triangles.len()], round: 0 }
    }

    /// Faces sharing corner `v`.
    pub fn around(&self, v: u32) -> &[u32] {
        &self.faces[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }

    /// Whether face `b` is within `k` corner-sharing steps of face `a`.
    pub fn within(&mut self, mesh: &Mesh, a: u32, b: u32, k: usize) -> bool {
        self.round += 1;
        let round = self.round;
        let mut front = vec![a];
        self.stamp[a as usize] = round;
        for _ in 0..k {
            let mut next = Vec::new();
            for &f in &front {
                for &v in &mesh.triangles[f as usize] {
                    let range = self.start[v as usize] as usize..self.start[v as usize + 1] as usize;
                    for k in range {
                        let g = self.faces[k];
                        if g == b {
                            return true;
                        }
                        if self.stamp[g as usize] != round {
                            self.stamp[g as usize] = round;
                            next.push(g);
                        }
                    }
                }
            }
            front = next;
        }
        a == b
    }
}

/// Rounds of convergence propagation (each spreads the implied depth one face further).
const PROPAGATION_ROUNDS: usize = 16;

/// Convergence propagation (thesis 3.3.4) for the overlap of sharp features, where a
/// prism reaches a face within [`OverlapOptions::SHARP_RINGS`] of its own: the owner
/// takes the depth a converged neighbour implies (or one that already inherited),
/// and, where no neighbour converged (a fold whose border planes stay apart, as on a
/// crumpled scanned wall), the depth the fold implies: just short of where its other
/// side begins. Channels (faces far apart on the surface) are left to the handler.
/// Returns the prisms shortened; `ex` and `pairs` are brought up to date.
fn propagate(work: &mut Work, ex: &mut Extrusion, pairs: &mut Vec<Pair>) -> usize {
    let mut rings = Rings::new(&work.mesh);
    let mut inherited = vec![false; work.mesh.triangles.len()];
    let mut count = 0;
    let margin = work.touch;
    for _ in 0..PROPAGATION_ROUNDS {
        let brush_of = work.brush_of(ex);
        let sharp: Vec<Pair> = pairs
            .iter()
            .filter(|p| rings.within(&work.mesh, p.owner, p.other, OverlapOptions::SHARP_RINGS))
            .copied()
            .collect();
        let mut changed_faces = Vec::new();
        let mut i = 0;
        while i < sharp.len() {
            let t = sharp[i].owner as usize;
            let mut fold = f64::INFINITY;
            while i < sharp.len() && sharp[i].owner as usize == t {
                fold = fold.min(sharp[i].first_contact - work.touch - margin);
                i += 1;
            }
            let mut implied = f64::INFINITY;
            for &nb in &work.adj.neighbours[t] {
                if nb == NO_NEIGHBOUR {
                    continue;
                }
                let nb = nb as usize;
                let b = brush_of[nb];
                let converged = b != u32::MAX && ex.converged_at[b as usize].is_some();
                if converged || inherited[nb] {
                    implied = implied.min(work.reach(ex, &brush_of, nb));
                }
            }
            // A converged neighbour's depth first; the fold's own when that is not enough.
            let reach = work.reach(ex, &brush_of, t);
            let target = if implied < reach && implied < fold + margin { implied } else { fold };
            let target = if target >= reach { reach * 0.8 } else { target };
            if target < work.depths[t] - 1e-9 && target >= work.min_thickness {
                work.depths[t] = target;
                if !inherited[t] {
                    inherited[t] = true;
                    count += 1;
                }
                changed_faces.push(t as u32);
            }
        }
        if changed_faces.is_empty() {
            break;
        }
        work.depths_changed(ex, pairs, &changed_faces);
        if pairs.is_empty() {
            break;
        }
    }
    count
}

/// The result of [`resolve`].
pub(crate) struct Resolved {
    pub work: Work,
    pub extrusion: Extrusion,
    pub report: OverlapReport,
    /// The overlap faces found (before propagation): their corners, map units.
    pub found: Vec<[DVec3; 3]>,
}

/// Detect offset overlap on the extrusion of `work` and resolve it as `opts` says.
///
/// # Errors
/// [`Unresolved`] when overlap faces remain: no handler was chosen, or it failed.
pub(crate) fn resolve(mut work: Work, opts: &OverlapOptions) -> Result<Resolved, Unresolved> {
    let mut ex = work.extrude();
    let mut pairs = work.detect(&ex);
    let found_ids = overlap_faces(&pairs);
    let found: Vec<[DVec3; 3]> = found_ids.iter().map(|&f| work.mesh.corners(f as usize)).collect();
    let mut report = OverlapReport { found_faces: found_ids.len(), ..OverlapReport::default() };
    if !pairs.is_empty() && opts.propagate {
        report.propagated = propagate(&mut work, &mut ex, &mut pairs);
        report.shortened = report.propagated;
    }
    if pairs.is_empty() {
        return Ok(Resolved { work, extrusion: ex, report, found });
    }
    let faces = overlap_faces(&pairs);
    report.faces = faces.len();
    report.pairs = pairs.len();
    report.min_separation = min_separation(&pairs);
    let unresolved = |handler| Unresolved {
        handler,
        faces: faces.len(),
        min_separation: min_separation(&pairs),
        first: faces.iter().take(5).copied().collect(),
        found: faces.len(),
        at: faces.iter().take(5).map(|&f| centroid(&work.mesh, f)).collect(),
    };
    let Some(handler) = opts.handler else { return Err(unresolved(None)) };
    let chosen = if handler == OverlapHandler::Any {
        let mut best: Option<(f64, handlers::Outcome)> = None;
        for h in OverlapHandler::CHOICES {
            let got = handlers::apply(h, work.clone(), &ex, &pairs, opts);
            report.evaluated.push((h, got.as_ref().map(|o| o.report.change)));
            if let Some(o) = got
                && best.as_ref().is_none_or(|(c, _)| o.report.change < *c)
            {
                best = Some((o.report.change, o));
            }
        }
        best.map(|(_, o)| o)
    } else {
        handlers::apply(handler, work.clone(), &ex, &pairs, opts)
    };
    let outcome = match chosen {
        Some(o) => o,
        None => {
            // The last resort: dynamic offsets down to the thinnest brush kept.
            let floor = handlers::thin_floor(&work);
            let (work, extrusion, left, rounds, shortened, change) =
                handlers::thin_out(work, &ex, &pairs, opts);
            if !left.is_empty() {
                let faces = overlap_faces(&left);
                return Err(Unresolved {
                    handler: Some(handler),
                    faces: faces.len(),
                    min_separation: min_separation(&left),
                    first: faces.iter().take(5).copied().collect(),
                    found: report.faces,
                    at: faces.iter().take(5).map(|&f| centroid(&work.mesh, f)).collect(),
                });
            }
            let mut o = handlers::Outcome::new(OverlapHandler::DynamicOffset, work, extrusion, rounds);
            o.report.shortened = shortened;
            o.report.change = change;
            report.thinned = Some(floor);
            o
        }
    };
    let done = outcome.report;
    report.handler = done.handler;
    report.rounds = done.rounds;
    report.change = done.change;
    report.moved_vertices = done.moved_vertices;
    report.max_displacement = done.max_displacement;
    report.shortened += done.shortened;
    report.removed_faces = done.removed_faces;
    report.added_faces = done.added_faces;
    Ok(Resolved { work: outcome.work, extrusion: outcome.extrusion, report, found })
}

/// Area-weighted vertex normals (zero for unused vertices).
pub(crate) fn vertex_normals(mesh: &Mesh) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; mesh.vertices.len()];
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let w = (b - a).cross(c - a);
        for &v in &mesh.triangles[t] {
            n[v as usize] += w;
        }
    }
    n.iter().map(|x| x.normalize_or_zero()).collect()
}

#[cfg(test)]
mod tests;
