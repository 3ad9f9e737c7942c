//! Quake III's bot navigation file (`.aas`, bspc's output) read from bytes, and what a
//! bot can reach in it ([`reach`]).
//!
//! The format is id's `aasfile.h` (as in github TTimo/bspc, `deps/botlib/aasfile.h`):
//! a header (`EAAS`, version 5, the .bsp's checksum, 14 lumps of offset and length; in
//! version 5 everything after the version is XORed with `i * 119`), then the lumps as
//! little-endian C structs. Element zero of edges, faces, areas and nodes is a dummy.
//! Every index is checked when the file is read, so the queries never panic on a bad
//! file: [`Aas::read`] names the lump and the byte offset of what is wrong.
//!
//! # Examples
//! ```
//! use quarry_core::bsp::aas::{Aas, AasError};
//! assert!(matches!(Aas::read(b"IBSP"), Err(AasError::Short { .. })));
//! ```

pub mod reach;

pub use reach::{Island, ReachError, Reached, Route, analyse, bsp_player_start};

use crate::geom::{Aabb, DVec3};

/// The lumps in file order, with the size of one record.
pub const LUMPS: [(&str, usize); 14] = [
    ("bboxes", 32),
    ("vertexes", 12),
    ("planes", 20),
    ("edges", 8),
    ("edgeindex", 4),
    ("faces", 24),
    ("faceindex", 4),
    ("areas", 48),
    ("areasettings", 28),
    ("reachability", 44),
    ("nodes", 12),
    ("portals", 20),
    ("portalindex", 4),
    ("clusters", 16),
];

const HEADER: usize = 8 + 4 + 14 * 8;

/// Face flags (`FACE_*`).
pub const FACE_GROUND: i32 = 4;
/// Area flags (`AREA_*`): the bot can stand on the ground here.
pub const AREA_GROUNDED: i32 = 1;
/// Area flag: routing is disabled in the area.
pub const AREA_DISABLED: i32 = 8;
/// Area contents the default bot avoids (`AREACONTENTS_LAVA | SLIME | DONOTENTER`).
pub const AREACONTENTS_AVOIDED: i32 = 2 | 4 | 256;

/// Why an .aas file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AasError {
    /// Shorter than the header.
    #[error("not an .aas file: {len} bytes, shorter than the {HEADER}-byte header")]
    Short {
        /// The file's length.
        len: usize,
    },
    /// The first four bytes are not `EAAS`.
    #[error("not an .aas file: it starts with {found:?}, not \"EAAS\"")]
    Ident {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// A version other than 4 or 5.
    #[error("the .aas file is version {0}, not 5 (or 4)")]
    Version(i32),
    /// A lump outside the file or not a whole number of records.
    #[error("lump {lump} at offset {offset}, {len} bytes: {what} (the file has {file} bytes)")]
    Lump {
        /// The lump's name (`aasfile.h`'s, e.g. "areas").
        lump: &'static str,
        /// Its offset in the file.
        offset: i64,
        /// Its length.
        len: i64,
        /// The file's length.
        file: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A record refers to something that is not there.
    #[error("lump {lump}, record {index} at byte {offset}: {what}")]
    Index {
        /// The lump holding the record.
        lump: &'static str,
        /// The record's number in the lump.
        index: usize,
        /// The record's byte offset in the file.
        offset: usize,
        /// What it refers to, and the count there is.
        what: String,
    },
}

/// A bounding box bspc built the areas for (`aas_bbox_t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BBox {
    /// `PRESENCE_NORMAL` (2) or `PRESENCE_CROUCH` (4).
    pub presence: i32,
    /// Flags.
    pub flags: i32,
    /// Corners relative to the origin.
    pub mins: DVec3,
    /// Largest corner.
    pub maxs: DVec3,
}

/// A plane (`aas_plane_t`): `normal . p = dist`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AasPlane {
    /// Unit normal.
    pub normal: DVec3,
    /// Distance from the origin.
    pub dist: f64,
    /// Axial type (0-2) or not (3-5).
    pub kind: i32,
}

/// A face (`aas_face_t`): a convex polygon between two areas or an area and solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Its plane.
    pub plane: i32,
    /// `FACE_*` flags.
    pub flags: i32,
    /// Edges in the edge index.
    pub num_edges: i32,
    /// First of them.
    pub first_edge: i32,
    /// Area in front (0: solid).
    pub front: i32,
    /// Area behind.
    pub back: i32,
}

/// An area (`aas_area_t`): a convex space the bot's origin can be in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    /// Faces in the face index (negative index: the face's normal points out of the area).
    pub num_faces: i32,
    /// First of them.
    pub first_face: i32,
    /// Bounding box.
    pub bounds: Aabb,
    /// bspc's centre.
    pub center: DVec3,
}

/// An area's settings (`aas_areasettings_t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaSettings {
    /// `AREACONTENTS_*`.
    pub contents: i32,
    /// `AREA_*` flags.
    pub flags: i32,
    /// `PRESENCE_*` bits.
    pub presence: i32,
    /// Cluster (negative: a portal).
    pub cluster: i32,
    /// Number in the cluster.
    pub cluster_area: i32,
    /// Reachabilities from this area.
    pub num_reach: i32,
    /// First of them.
    pub first_reach: i32,
}

/// A way from one area to another (`aas_reachability_t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reachability {
    /// The area reached.
    pub area: i32,
    /// Face towards it.
    pub face: i32,
    /// Edge towards it.
    pub edge: i32,
    /// Where the move starts.
    pub start: DVec3,
    /// Where it ends.
    pub end: DVec3,
    /// `TRAVEL_*` (low 24 bits) and team flags.
    pub travel: i32,
    /// Travel time in hundredths of a second.
    pub time: u16,
}

/// A node of the area tree (`aas_node_t`): children > 0 nodes, < 0 areas, 0 solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Splitting plane.
    pub plane: i32,
    /// Front and back child.
    pub children: [i32; 2],
}

/// A cluster portal (`aas_portal_t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Portal {
    /// The area that is the portal.
    pub area: i32,
    /// Cluster in front.
    pub front: i32,
    /// Cluster behind.
    pub back: i32,
    /// Its number in both clusters.
    pub cluster_area: [i32; 2],
}

/// A cluster (`aas_cluster_t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cluster {
    /// Areas in it.
    pub num_areas: i32,
    /// Areas with reachabilities.
    pub num_reach_areas: i32,
    /// Portals.
    pub num_portals: i32,
    /// First portal in the portal index.
    pub first_portal: i32,
}

/// A whole .aas file, its indices checked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Aas {
    /// The version (5, or the older 4).
    pub version: i32,
    /// The .bsp's checksum bspc recorded.
    pub bsp_checksum: i32,
    /// Bot boxes.
    pub bboxes: Vec<BBox>,
    /// Vertices.
    pub vertexes: Vec<DVec3>,
    /// Planes.
    pub planes: Vec<AasPlane>,
    /// Edges (two vertex numbers).
    pub edges: Vec<[i32; 2]>,
    /// Edge index (negative: the edge reversed).
    pub edge_index: Vec<i32>,
    /// Faces.
    pub faces: Vec<Face>,
    /// Face index (negative: reversed).
    pub face_index: Vec<i32>,
    /// Areas.
    pub areas: Vec<Area>,
    /// One settings record an area.
    pub settings: Vec<AreaSettings>,
    /// Reachabilities.
    pub reach: Vec<Reachability>,
    /// The area tree (node 1 is the root).
    pub nodes: Vec<Node>,
    /// Cluster portals.
    pub portals: Vec<Portal>,
    /// Portal index.
    pub portal_index: Vec<i32>,
    /// Clusters.
    pub clusters: Vec<Cluster>,
}

/// Little-endian readers over one record.
struct Rec<'a>(&'a [u8]);

impl Rec<'_> {
    fn i(&self, at: usize) -> i32 {
        i32::from_le_bytes([self.0[at], self.0[at + 1], self.0[at + 2], self.0[at + 3]])
    }
    fn f(&self, at: usize) -> f64 {
        f64::from(f32::from_le_bytes([self.0[at], self.0[at + 1], self.0[at + 2], self.0[at + 3]]))
    }
    fn v(&self, at: usize) -> DVec3 {
        DVec3::new(self.f(at), self.f(at + 4), self.f(at + 8))
    }
}

impl Aas {
    /// Reads an .aas file (bspc's output), checking every lump's bounds and every index.
    pub fn read(bytes: &[u8]) -> Result<Aas, AasError> {
        if bytes.len() < HEADER {
            return Err(AasError::Short { len: bytes.len() });
        }
        let ident = [bytes[0], bytes[1], bytes[2], bytes[3]];
        if &ident != b"EAAS" {
            return Err(AasError::Ident { found: ident });
        }
        let version = Rec(bytes).i(4);
        if version != 4 && version != 5 {
            return Err(AasError::Version(version));
        }
        let mut header = bytes[..HEADER].to_vec();
        if version == 5 {
            for (i, b) in header[8..].iter_mut().enumerate() {
                *b ^= (i as u8).wrapping_mul(119);
            }
        }
        let h = Rec(&header);
        let mut lumps: [&[u8]; 14] = [&[]; 14];
        let mut starts = [0usize; 14];
        for (n, &(lump, size)) in LUMPS.iter().enumerate() {
            let (offset, len) = (i64::from(h.i(12 + 8 * n)), i64::from(h.i(16 + 8 * n)));
            let bad = |what| AasError::Lump { lump, offset, len, file: bytes.len(), what };
            if offset < 0 || len < 0 {
                return Err(bad("negative offset or length"));
            }
            if offset + len > bytes.len() as i64 {
                return Err(bad("past the end of the file"));
            }
            if !(len as usize).is_multiple_of(size) {
                return Err(bad("not a whole number of records"));
            }
            lumps[n] = &bytes[offset as usize..(offset + len) as usize];
            starts[n] = offset as usize;
        }
        fn records<T>(l: &[u8], size: usize, f: impl Fn(Rec) -> T) -> Vec<T> {
            l.chunks_exact(size).map(|c| f(Rec(c))).collect()
        }
        let aas = Aas {
            version,
            bsp_checksum: h.i(8),
            bboxes: records(lumps[0], 32, |r| BBox {
                presence: r.i(0),
                flags: r.i(4),
                mins: r.v(8),
                maxs: r.v(20),
            }),
            vertexes: records(lumps[1], 12, |r| r.v(0)),
            planes: records(lumps[2], 20, |r| AasPlane { normal: r.v(0), dist: r.f(12), kind: r.i(16) }),
            edges: records(lumps[3], 8, |r| [r.i(0), r.i(4)]),
            edge_index: records(lumps[4], 4, |r| r.i(0)),
            faces: records(lumps[5], 24, |r| Face {
                plane: r.i(0),
                flags: r.i(4),
                num_edges: r.i(8),
                first_edge: r.i(12),
                front: r.i(16),
                back: r.i(20),
            }),
            face_index: records(lumps[6], 4, |r| r.i(0)),
            areas: records(lumps[7], 48, |r| Area {
                num_faces: r.i(4),
                first_face: r.i(8),
                bounds: Aabb { min: r.v(12), max: r.v(24) },
                center: r.v(36),
            }),
            settings: records(lumps[8], 28, |r| AreaSettings {
                contents: r.i(0),
                flags: r.i(4),
                presence: r.i(8),
                cluster: r.i(12),
                cluster_area: r.i(16),
                num_reach: r.i(20),
                first_reach: r.i(24),
            }),
            reach: records(lumps[9], 44, |r| Reachability {
                area: r.i(0),
                face: r.i(4),
                edge: r.i(8),
                start: r.v(12),
                end: r.v(24),
                travel: r.i(36),
                time: u16::from_le_bytes([r.0[40], r.0[41]]),
            }),
            nodes: records(lumps[10], 12, |r| Node { plane: r.i(0), children: [r.i(4), r.i(8)] }),
            portals: records(lumps[11], 20, |r| Portal {
                area: r.i(0),
                front: r.i(4),
                back: r.i(8),
                cluster_area: [r.i(12), r.i(16)],
            }),
            portal_index: records(lumps[12], 4, |r| r.i(0)),
            clusters: records(lumps[13], 16, |r| Cluster {
                num_areas: r.i(0),
                num_reach_areas: r.i(4),
                num_portals: r.i(8),
                first_portal: r.i(12),
            }),
        };
        aas.check(&starts)?;
        Ok(aas)
    }

    /// Every index the queries follow is in range.
    fn check(&self, starts: &[usize; 14]) -> Result<(), AasError> {
        let bad = |lump: usize, index: usize, what: String| AasError::Index {
            lump: LUMPS[lump].0,
            index,
            offset: starts[lump] + index * LUMPS[lump].1,
            what,
        };
        // a number in 0..n, or a slice first..first+num of 0..n
        let within = |i: i32, n: usize| i >= 0 && (i as usize) < n;
        let span = |first: i32, num: i32, n: usize| {
            first >= 0 && num >= 0 && i64::from(first) + i64::from(num) <= n as i64
        };
        for (i, e) in self.edges.iter().enumerate() {
            if !e.iter().all(|&v| within(v, self.vertexes.len())) {
                return Err(bad(3, i, format!("vertex {e:?} of {} vertexes", self.vertexes.len())));
            }
        }
        for (i, &e) in self.edge_index.iter().enumerate() {
            if !within(e.checked_abs().unwrap_or(-1), self.edges.len()) {
                return Err(bad(4, i, format!("edge {e} of {} edges", self.edges.len())));
            }
        }
        for (i, f) in self.faces.iter().enumerate() {
            if !within(f.plane, self.planes.len()) {
                return Err(bad(5, i, format!("plane {} of {} planes", f.plane, self.planes.len())));
            }
            if !span(f.first_edge, f.num_edges, self.edge_index.len()) {
                let n = self.edge_index.len();
                return Err(bad(
                    5,
                    i,
                    format!("edges {}+{} of an edge index of {n}", f.first_edge, f.num_edges),
                ));
            }
            if !within(f.front, self.areas.len()) || !within(f.back, self.areas.len()) {
                let n = self.areas.len();
                return Err(bad(5, i, format!("areas {} and {} of {n} areas", f.front, f.back)));
            }
        }
        for (i, &f) in self.face_index.iter().enumerate() {
            if !within(f.checked_abs().unwrap_or(-1), self.faces.len()) {
                return Err(bad(6, i, format!("face {f} of {} faces", self.faces.len())));
            }
        }
        for (i, a) in self.areas.iter().enumerate() {
            if !span(a.first_face, a.num_faces, self.face_index.len()) {
                let n = self.face_index.len();
                return Err(bad(
                    7,
                    i,
                    format!("faces {}+{} of a face index of {n}", a.first_face, a.num_faces),
                ));
            }
        }
        if self.settings.len() != self.areas.len() {
            let what = format!("{} area settings for {} areas", self.settings.len(), self.areas.len());
            return Err(bad(8, self.settings.len().min(self.areas.len()), what));
        }
        for (i, s) in self.settings.iter().enumerate() {
            if !span(s.first_reach, s.num_reach, self.reach.len()) {
                let n = self.reach.len();
                let what = format!("reachabilities {}+{} of {n}", s.first_reach, s.num_reach);
                return Err(bad(8, i, what));
            }
        }
        for (i, r) in self.reach.iter().enumerate() {
            if !within(r.area, self.areas.len()) {
                return Err(bad(9, i, format!("area {} of {} areas", r.area, self.areas.len())));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if !within(n.plane, self.planes.len()) {
                return Err(bad(10, i, format!("plane {} of {} planes", n.plane, self.planes.len())));
            }
            for &c in &n.children {
                let ok = if c >= 0 {
                    within(c, self.nodes.len())
                } else {
                    within(c.checked_neg().unwrap_or(-1), self.areas.len())
                };
                if !ok {
                    let what = format!("child {c} ({} nodes, {} areas)", self.nodes.len(), self.areas.len());
                    return Err(bad(10, i, what));
                }
            }
        }
        Ok(())
    }

    /// The area the point is in (bspc's `AAS_PointAreaNum`: down the node tree from node
    /// 1), or `None` in solid (or on a tree that loops).
    pub fn point_area(&self, p: DVec3) -> Option<u32> {
        let mut node = 1i32;
        for _ in 0..=self.nodes.len() {
            if node <= 0 {
                break;
            }
            let n = self.nodes.get(node as usize)?;
            let plane = self.planes.get(n.plane as usize)?;
            node = if p.dot(plane.normal) - plane.dist > 0.0 { n.children[0] } else { n.children[1] };
        }
        if node >= 0 {
            return None;
        }
        Some(node.unsigned_abs())
    }

    /// Face `f`'s polygon, its vertices in order.
    pub fn face_points(&self, f: usize) -> impl Iterator<Item = DVec3> + '_ {
        let face = self.faces[f];
        let first = face.first_edge as usize;
        self.edge_index[first..first + face.num_edges as usize].iter().map(move |&e| {
            let edge = self.edges[e.unsigned_abs() as usize];
            self.vertexes[edge[usize::from(e < 0)] as usize]
        })
    }

    /// The plan (x-y) area of area `a`'s ground faces: the floor a bot stands on there.
    pub fn floor_area(&self, a: usize) -> f64 {
        let area = self.areas[a];
        let first = area.first_face as usize;
        self.face_index[first..first + area.num_faces as usize]
            .iter()
            .map(|&f| f.unsigned_abs() as usize)
            .filter(|&f| self.faces[f].flags & FACE_GROUND != 0)
            .map(|f| {
                let p: Vec<DVec3> = self.face_points(f).collect();
                let twice: f64 = (0..p.len())
                    .map(|i| {
                        let (a, b) = (p[i], p[(i + 1) % p.len()]);
                        a.x * b.y - b.x * a.y
                    })
                    .sum();
                twice.abs() / 2.0
            })
            .sum()
    }

    /// Whether area `a` is grounded (`AREA_GROUNDED`).
    pub fn grounded(&self, a: usize) -> bool {
        self.settings.get(a).is_some_and(|s| s.flags & AREA_GROUNDED != 0)
    }

    /// The reachabilities out of area `a`.
    pub fn reach_from(&self, a: usize) -> &[Reachability] {
        let s = self.settings[a];
        &self.reach[s.first_reach as usize..(s.first_reach + s.num_reach) as usize]
    }
}

#[cfg(test)]
mod tests;
