//! The region plan as files, so an existing batch engine (a Kubernetes Indexed Job, a
//! Slurm array) runs the leaves: a manifest (serde; the CLI writes it as JSON), one
//! points file per leaf (binary PLY: its own and its border points, with their index
//! in the cloud and an `owned` flag), and one faces file per leaf. Every file names
//! its plan and leaf and carries a checksum of its body, so a missing, cut or stale file
//! is caught before it can change the surface.
//!
//! The core only encodes and decodes bytes; reading and writing files is the caller's.

use super::{Aabb, Frame, Leaf, Plan, RegionFaces, RegionInput, Space};
use crate::digest::fnv1a64_hex;
use crate::geom::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format` field of every manifest this version writes.
pub const MANIFEST_FORMAT: &str = "quarry-regions 1";
const FACES_MAGIC: &str = "quarry region faces 1";

/// A box for JSON: `[[min x, y, z], [max x, y, z]]`, infinite sides as `null`.
pub type BoxRepr = [[Option<f64>; 3]; 2];

fn to_repr(b: &Aabb) -> BoxRepr {
    let f = |v: f64| if v.is_finite() { Some(v) } else { None };
    [[f(b.min.x), f(b.min.y), f(b.min.z)], [f(b.max.x), f(b.max.y), f(b.max.z)]]
}

fn from_repr(r: &BoxRepr) -> Aabb {
    let lo = |v: Option<f64>| v.unwrap_or(f64::NEG_INFINITY);
    let hi = |v: Option<f64>| v.unwrap_or(f64::INFINITY);
    Aabb {
        min: DVec3::new(lo(r[0][0]), lo(r[0][1]), lo(r[0][2])),
        max: DVec3::new(hi(r[1][0]), hi(r[1][1]), hi(r[1][2])),
    }
}

/// The plan of a distributed run: what `quarry points2tss --plan DIR` writes as
/// `DIR/manifest.json`, and what `--region` and `--merge` read back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The plan's id ([`plan_id`]): every region file names it.
    pub plan: String,
    /// The mesher (`terrain` or `closed`).
    pub method: String,
    /// The mesher's settings by name (e.g. `max_edge`), as the CLI spells them.
    pub settings: BTreeMap<String, String>,
    /// The input file names, for messages.
    pub input: String,
    /// Points in the cloud.
    pub points: usize,
    /// Repeated points removed when the cloud was combined.
    pub duplicates_removed: usize,
    /// File point at the cloud's zero (the points are stored relative to it).
    pub origin: [f64; 3],
    /// Where the split is made.
    pub space: Space,
    /// Most points per leaf.
    pub max_points: usize,
    /// First border, in spacings.
    pub margin: f64,
    /// Box of all points.
    pub bounds: BoxRepr,
    /// The cloud's known mesh boundary (its plan-view hull for the terrain mesher).
    pub boundary: Vec<[u32; 2]>,
    /// The boundary's ends: `[index, x, y, z]` (index as a number).
    pub corners: Vec<[f64; 4]>,
    /// The cloud's convex hull facets (the closed mesher's known boundary).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facets: Vec<[u32; 3]>,
    /// One entry per leaf; region K is `regions[K]`.
    pub regions: Vec<ManifestRegion>,
}

/// One leaf in the [`Manifest`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestRegion {
    /// Its points file, relative to the plan's folder.
    pub points_file: String,
    /// Its faces file (written by `--region`), relative to the plan's folder.
    pub faces_file: String,
    /// The leaf's part of space.
    pub cell: BoxRepr,
    /// The first border's boxes.
    pub covered: Vec<BoxRepr>,
    /// Points it owns.
    pub owned: usize,
    /// Border points in its points file.
    pub border: usize,
}

/// The file names of region `k`: `region-0007.points` and `region-0007.faces`.
pub fn region_file_names(k: usize) -> (String, String) {
    (format!("region-{k:04}.points"), format!("region-{k:04}.faces"))
}

/// The id of a plan: a checksum of the points (their bits, in order) and of everything
/// that decides the split and the faces.
pub fn plan_id(
    points: &[DVec3],
    method: &str,
    settings: &BTreeMap<String, String>,
    max_points: usize,
    margin: f64,
) -> String {
    let mut bytes = Vec::with_capacity(points.len() * 24 + 128);
    for p in points {
        for v in [p.x, p.y, p.z] {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
    }
    bytes.extend_from_slice(method.as_bytes());
    for (k, v) in settings {
        bytes.extend_from_slice(format!("\n{k}={v}").as_bytes());
    }
    bytes.extend_from_slice(format!("\n{max_points}\n{}", margin.to_bits()).as_bytes());
    fnv1a64_hex(&bytes)
}

/// What a [`Manifest`] records beside the [`Plan`] itself.
#[derive(Clone, Debug, PartialEq)]
pub struct About {
    /// The plan's id ([`plan_id`]).
    pub id: String,
    /// The mesher (`terrain` or `closed`).
    pub method: String,
    /// The mesher's settings by name.
    pub settings: BTreeMap<String, String>,
    /// The input file names.
    pub input: String,
    /// File point at the cloud's zero.
    pub origin: DVec3,
    /// Repeated points removed when the cloud was combined.
    pub duplicates_removed: usize,
}

impl Manifest {
    /// The manifest of `plan`; `border[k]`: border points in leaf k's points file.
    pub fn new(plan: &Plan, about: About, border: &[usize]) -> Manifest {
        let f = &plan.frame;
        let regions = plan
            .leaves
            .iter()
            .enumerate()
            .map(|(k, leaf): (usize, &Leaf)| {
                let (points_file, faces_file) = region_file_names(k);
                ManifestRegion {
                    points_file,
                    faces_file,
                    cell: to_repr(&leaf.cell),
                    covered: leaf.covered.iter().map(to_repr).collect(),
                    owned: leaf.owned.len(),
                    border: border.get(k).copied().unwrap_or(0),
                }
            })
            .collect();
        Manifest {
            format: MANIFEST_FORMAT.into(),
            plan: about.id,
            method: about.method,
            settings: about.settings,
            input: about.input,
            points: f.points,
            duplicates_removed: about.duplicates_removed,
            origin: about.origin.to_array(),
            space: f.space,
            max_points: plan.options.max_points,
            margin: plan.options.margin,
            bounds: to_repr(&f.bounds),
            boundary: f.boundary.clone(),
            corners: f.corners.iter().map(|(i, p)| [*i as f64, p.x, p.y, p.z]).collect(),
            facets: f.facets.clone(),
            regions,
        }
    }

    /// The frame every leaf checks its faces against.
    pub fn frame(&self) -> Frame {
        let corners = self.corners.iter().map(|c| (c[0] as u32, DVec3::new(c[1], c[2], c[3]))).collect();
        Frame::new(self.space, from_repr(&self.bounds), self.boundary.clone(), self.points, corners)
            .with_facets(self.facets.clone())
    }

    /// Leaf `k`'s cell.
    pub fn cell(&self, k: usize) -> Aabb {
        from_repr(&self.regions[k].cell)
    }

    /// Leaf `k`'s first border boxes.
    pub fn covered(&self, k: usize) -> Vec<Aabb> {
        self.regions[k].covered.iter().map(from_repr).collect()
    }

    /// Leaves whose cell meets `b`.
    pub fn regions_meeting(&self, b: &Aabb) -> Vec<usize> {
        (0..self.regions.len()).filter(|&k| super::overlaps(&self.cell(k), b, self.space)).collect()
    }
}

/// What is wrong with a region file (the caller adds the file name and what to run).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegionFileError {
    /// Not a file of this kind at all.
    #[error("it is not a Quarry region {kind} file ({why})")]
    NotRegionFile {
        /// `points` or `faces`.
        kind: &'static str,
        /// What was found instead.
        why: String,
    },
    /// The header promises more than the file holds.
    #[error("it is cut short: its header promises {expected} bytes of data, it holds {found}")]
    Truncated {
        /// Bytes promised.
        expected: usize,
        /// Bytes present.
        found: usize,
    },
    /// The body does not match its checksum.
    #[error("it is damaged: its data does not match its checksum")]
    Damaged,
    /// Written for another plan.
    #[error("it belongs to plan {found}, but the manifest is plan {expected}")]
    OtherPlan {
        /// Plan named in the file.
        found: String,
        /// Plan of the manifest.
        expected: String,
    },
    /// Written for another leaf.
    #[error("it holds region {found} of {found_of}, not region {expected} of {expected_of}")]
    OtherRegion {
        /// Leaf named in the file.
        found: usize,
        /// Leaves named in the file.
        found_of: usize,
        /// Leaf expected.
        expected: usize,
        /// Leaves in the manifest.
        expected_of: usize,
    },
    /// Its content contradicts the manifest.
    #[error("{0}")]
    Mismatch(String),
}

/// A decoded region points file.
#[derive(Clone, Debug, PartialEq)]
pub struct PointFile {
    /// Its leaf.
    pub region: usize,
    /// Leaves in its plan.
    pub regions: usize,
    /// Its plan.
    pub plan: String,
    /// Index in the cloud, position (relative to the origin), owned flag.
    pub points: Vec<(u32, DVec3, bool)>,
}

impl PointFile {
    /// The leaf's input for the mesher, with the border it was written with.
    pub fn input(&self, cell: Aabb, covered: Vec<Aabb>) -> RegionInput {
        RegionInput::new(self.region, cell, covered, self.points.iter().copied())
    }
}

const POINT_RECORD: usize = 8 * 3 + 4 + 1;

/// Region `k` of `n` of plan `plan` as a binary PLY (`double x y z`, `uint id`,
/// `uchar owned`): its own points and its border points.
pub fn encode_points(plan: &str, k: usize, n: usize, input: &RegionInput) -> Vec<u8> {
    let mut body = Vec::with_capacity(input.ids.len() * POINT_RECORD);
    for i in 0..input.ids.len() {
        let p = input.points[i];
        for v in [p.x, p.y, p.z] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        body.extend_from_slice(&input.ids[i].to_le_bytes());
        body.push(u8::from(input.owned[i]));
    }
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment quarry region {k} of {n}\ncomment quarry plan {plan}\ncomment quarry digest {}\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty uint id\nproperty uchar owned\nend_header\n",
        fnv1a64_hex(&body),
        input.ids.len()
    )
    .into_bytes();
    out.extend_from_slice(&body);
    out
}

/// Split a text header ending in `end_header\n` from its body.
fn split_header<'a>(
    bytes: &'a [u8],
    kind: &'static str,
) -> Result<(Vec<&'a str>, &'a [u8]), RegionFileError> {
    let not = |why: &str| RegionFileError::NotRegionFile { kind, why: why.into() };
    let limit = bytes.len().min(1 << 16);
    let marker = b"end_header\n";
    let end = bytes[..limit]
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or_else(|| not("no header ending in end_header"))?;
    let head = std::str::from_utf8(&bytes[..end]).map_err(|_| not("its header is not text"))?;
    Ok((head.lines().collect(), &bytes[end + marker.len()..]))
}

fn field<'a>(lines: &[&'a str], prefix: &str, kind: &'static str) -> Result<&'a str, RegionFileError> {
    lines
        .iter()
        .find_map(|l| l.strip_prefix(prefix))
        .map(str::trim)
        .ok_or_else(|| RegionFileError::NotRegionFile { kind, why: format!("no `{}` line", prefix.trim()) })
}

fn number(s: &str, what: &str, kind: &'static str) -> Result<usize, RegionFileError> {
    s.parse().map_err(|_| RegionFileError::NotRegionFile { kind, why: format!("`{s}` is not a {what}") })
}

/// "K of N".
fn region_of(s: &str, kind: &'static str) -> Result<(usize, usize), RegionFileError> {
    let (k, n) = s.split_once(" of ").ok_or_else(|| RegionFileError::NotRegionFile {
        kind,
        why: format!("`region {s}` is not `region K of N`"),
    })?;
    Ok((number(k, "region number", kind)?, number(n, "region count", kind)?))
}

/// Read back [`encode_points`].
///
/// # Errors
/// Not such a file, cut short, or damaged.
pub fn decode_points(bytes: &[u8]) -> Result<PointFile, RegionFileError> {
    const KIND: &str = "points";
    if !bytes.starts_with(b"ply\n") {
        return Err(RegionFileError::NotRegionFile {
            kind: KIND,
            why: "it does not start with `ply`".into(),
        });
    }
    let (lines, body) = split_header(bytes, KIND)?;
    let want = [
        "property double x",
        "property double y",
        "property double z",
        "property uint id",
        "property uchar owned",
    ];
    let props: Vec<&str> = lines.iter().copied().filter(|l| l.starts_with("property")).collect();
    if props != want || !lines.contains(&"format binary_little_endian 1.0") {
        return Err(RegionFileError::NotRegionFile {
            kind: KIND,
            why: "its vertex layout is not x y z id owned".into(),
        });
    }
    let (region, regions) = region_of(field(&lines, "comment quarry region ", KIND)?, KIND)?;
    let plan = field(&lines, "comment quarry plan ", KIND)?.to_string();
    let digest = field(&lines, "comment quarry digest ", KIND)?;
    let count = number(field(&lines, "element vertex ", KIND)?, "vertex count", KIND)?;
    let expected = count.saturating_mul(POINT_RECORD);
    if body.len() < expected {
        return Err(RegionFileError::Truncated { expected, found: body.len() });
    }
    let body = &body[..expected];
    if fnv1a64_hex(body) != digest {
        return Err(RegionFileError::Damaged);
    }
    let (records, _) = body.as_chunks::<POINT_RECORD>();
    let points = records
        .iter()
        .map(|r| {
            let f = |o: usize| {
                let mut b = [0u8; 8];
                b.copy_from_slice(&r[o..o + 8]);
                f64::from_le_bytes(b)
            };
            let id = u32::from_le_bytes([r[24], r[25], r[26], r[27]]);
            (id, DVec3::new(f(0), f(8), f(16)), r[28] != 0)
        })
        .collect();
    Ok(PointFile { region, regions, plan, points })
}

/// A decoded region faces file.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceFile<const N: usize = 3> {
    /// Its plan.
    pub plan: String,
    /// Leaves in its plan.
    pub regions: usize,
    /// The faces and figures.
    pub faces: RegionFaces<N>,
    /// How many times the leaf's border was widened.
    pub widenings: usize,
}

/// The faces (or, `N` = 4, tetrahedra) leaf `faces.leaf` of `n` kept, for the merge
/// step.
pub fn encode_faces<const N: usize>(
    plan: &str,
    n: usize,
    faces: &RegionFaces<N>,
    widenings: usize,
) -> Vec<u8> {
    let mut body = Vec::with_capacity(faces.triangles.len() * 4 * N + faces.dropped.len() * 4);
    for t in &faces.triangles {
        for v in t {
            body.extend_from_slice(&v.to_le_bytes());
        }
    }
    for d in &faces.dropped {
        body.extend_from_slice(&d.to_le_bytes());
    }
    let corners = if N == 3 { String::new() } else { format!("corners {N}\n") };
    let mut out = format!(
        "{FACES_MAGIC}\nplan {plan}\nregion {} of {n}\n{corners}faces {}\ndropped {}\nborder {}\nwidenings {widenings}\ndigest {}\nend_header\n",
        faces.leaf,
        faces.triangles.len(),
        faces.dropped.len(),
        faces.border,
        fnv1a64_hex(&body),
    )
    .into_bytes();
    out.extend_from_slice(&body);
    out
}

/// Read back [`encode_faces`].
///
/// # Errors
/// Not such a file, cut short, or damaged.
pub fn decode_faces<const N: usize>(bytes: &[u8]) -> Result<FaceFile<N>, RegionFileError> {
    const KIND: &str = "faces";
    if !bytes.starts_with(FACES_MAGIC.as_bytes()) {
        return Err(RegionFileError::NotRegionFile {
            kind: KIND,
            why: format!("it does not start with `{FACES_MAGIC}`"),
        });
    }
    let (lines, body) = split_header(bytes, KIND)?;
    let plan = field(&lines, "plan ", KIND)?.to_string();
    let (leaf, regions) = region_of(field(&lines, "region ", KIND)?, KIND)?;
    let corners = match field(&lines, "corners ", KIND) {
        Ok(c) => number(c, "corner count", KIND)?,
        Err(_) => 3,
    };
    if corners != N {
        return Err(RegionFileError::NotRegionFile {
            kind: KIND,
            why: format!("its cells have {corners} corners, not {N}: it is from another method's plan"),
        });
    }
    let faces = number(field(&lines, "faces ", KIND)?, "face count", KIND)?;
    let dropped = number(field(&lines, "dropped ", KIND)?, "count", KIND)?;
    let border = number(field(&lines, "border ", KIND)?, "count", KIND)?;
    let widenings = number(field(&lines, "widenings ", KIND)?, "count", KIND)?;
    let digest = field(&lines, "digest ", KIND)?;
    let expected = faces.saturating_mul(4 * N).saturating_add(dropped.saturating_mul(4));
    if body.len() < expected {
        return Err(RegionFileError::Truncated { expected, found: body.len() });
    }
    let body = &body[..expected];
    if fnv1a64_hex(body) != digest {
        return Err(RegionFileError::Damaged);
    }
    let words: Vec<u32> = body.as_chunks::<4>().0.iter().map(|w| u32::from_le_bytes(*w)).collect();
    let (tri, drop) = words.split_at(faces * N);
    let triangles = tri.as_chunks::<N>().0.to_vec();
    Ok(FaceFile {
        plan,
        regions,
        faces: RegionFaces { leaf, triangles, dropped: drop.to_vec(), border },
        widenings,
    })
}
