//! DXF records -> entities in their block's (or the world's) coordinates.
//!
//! A record is a `0` tag and the tags that follow it up to the next `0`. The parser
//! turns each supported entity into [`Geom`] right away, applying the entity's own
//! object coordinate system (OCS), so that blocks can be instanced by INSERT later.

use super::notes::Notes;
use super::tags::{Tag, Tags, Val};
use crate::geom::DVec3;
use crate::read::ReadError;
use crate::read::shown;

/// Geometry of one entity, in the coordinates of the block (or model space) it is in.
#[derive(Debug)]
pub(super) enum Geom<'a> {
    /// POINT.
    Point(DVec3),
    /// LINE.
    Line(DVec3, DVec3),
    /// Polyline vertices (LWPOLYLINE, 2D and 3D POLYLINE).
    Poly { pts: Vec<DVec3>, closed: bool },
    /// 3DFACE corners; `tri` when the 4th corner repeats the 3rd.
    Face { c: [DVec3; 4], tri: bool },
    /// An indexed mesh (MESH, polyface and polygon-mesh POLYLINE).
    Mesh { verts: Vec<DVec3>, tris: Vec<[u32; 3]>, faces: usize },
    /// INSERT of a block.
    Insert(Box<Insert<'a>>),
    /// An entity that is not supported (counted when it is emitted).
    Skip,
}

/// An INSERT (block reference), possibly a MINSERT array.
#[derive(Debug)]
pub(super) struct Insert<'a> {
    pub block: &'a [u8],
    /// Insertion point in the INSERT's OCS.
    pub at: DVec3,
    pub scale: DVec3,
    /// Rotation about the OCS z, degrees.
    pub rotation: f64,
    pub extrusion: DVec3,
    pub cols: u32,
    pub rows: u32,
    pub col_spacing: f64,
    pub row_spacing: f64,
}

/// One entity as read.
#[derive(Debug)]
pub(super) struct Ent<'a> {
    /// Entity type as written (`LINE`, `3DFACE`, ...).
    pub kind: &'a [u8],
    /// Group 5, when present.
    pub handle: Option<&'a [u8]>,
    /// 1-based ordinal of the entity in the file.
    pub index: usize,
    /// Line (ASCII) or byte offset + 1 (binary) of its `0` tag.
    pub pos: usize,
    /// Group 67 = 1.
    pub paper: bool,
    pub geom: Geom<'a>,
}

/// `LINE #1F`, or `LINE, entity 12` without a handle.
pub(super) fn label(kind: &[u8], handle: Option<&[u8]>, index: usize) -> String {
    match handle {
        Some(h) => format!("{} #{}", shown(kind), shown(h)),
        None => format!("{}, entity {index}", shown(kind)),
    }
}

impl Ent<'_> {
    pub fn label(&self) -> String {
        label(self.kind, self.handle, self.index)
    }
}

/// A block definition.
#[derive(Debug)]
pub(super) struct Block<'a> {
    pub name: &'a [u8],
    pub base: DVec3,
    pub pos: usize,
    pub ents: Vec<Ent<'a>>,
}

/// How a run of entities ended.
pub(super) enum Stop<'a> {
    /// The bytes ended (no ENDSEC / EOF).
    Bytes,
    /// `0 ENDSEC`.
    EndSec,
    /// `0 EOF`.
    Eof,
    /// `0 ENDBLK`.
    EndBlk,
    /// `0 BLOCK` (a block started before the last one ended); its tags are in `buf`.
    Block(Tag<'a>),
}

/// A polyline VERTEX as read.
struct Vertex<'a> {
    p: DVec3,
    flags: i64,
    idx: [i64; 4],
    bulge: bool,
    pos: usize,
    handle: Option<&'a [u8]>,
}

/// Upper bound of the vertices a polygon mesh may declare (M x N), to refuse nonsense
/// before allocating.
const MAX_GRID: i64 = 1 << 28;

/// Reads records and parses them into entities.
pub(super) struct Parser<'a> {
    pub file: &'a str,
    tags: Tags<'a>,
    peeked: Option<Tag<'a>>,
    /// The tags of the current record (after its `0` tag).
    pub buf: Vec<Tag<'a>>,
    pub notes: Notes,
    count: usize,
}

impl<'a> Parser<'a> {
    pub fn new(file: &'a str, bytes: &'a [u8]) -> Result<Parser<'a>, ReadError> {
        Ok(Parser {
            file,
            tags: Tags::new(file, bytes)?,
            peeked: None,
            buf: Vec::new(),
            notes: Notes::default(),
            count: 0,
        })
    }

    fn peek(&mut self) -> Result<Option<Tag<'a>>, ReadError> {
        if self.peeked.is_none() {
            self.peeked = self.tags.next_tag()?;
        }
        Ok(self.peeked)
    }

    /// The next record's `0` tag, with its other tags in `self.buf`.
    pub fn next_record(&mut self) -> Result<Option<Tag<'a>>, ReadError> {
        self.buf.clear();
        let head = loop {
            let Some(t) = self.peek()? else {
                return Ok(None);
            };
            self.peeked = None;
            if t.code == 0 {
                break t;
            }
            // Only possible before the first record.
            self.notes.add("stray", || {
                (Some(t.pos), None, format!("group code {} before the first '0' record was ignored", t.code))
            });
        };
        while let Some(t) = self.peek()? {
            if t.code == 0 {
                break;
            }
            self.buf.push(t);
            self.peeked = None;
        }
        Ok(Some(head))
    }

    /// Skips records up to and including ENDSEC (or EOF).
    pub fn skip_section(&mut self) -> Result<Stop<'a>, ReadError> {
        loop {
            let Some(head) = self.next_record()? else {
                return Ok(Stop::Bytes);
            };
            if head.is("ENDSEC") {
                return Ok(Stop::EndSec);
            }
            if head.is("EOF") {
                return Ok(Stop::Eof);
            }
        }
    }

    /// Entities up to ENDSEC / EOF (and ENDBLK / BLOCK when `in_block`).
    pub fn entities(&mut self, out: &mut Vec<Ent<'a>>, in_block: bool) -> Result<Stop<'a>, ReadError> {
        loop {
            let Some(head) = self.next_record()? else {
                return Ok(Stop::Bytes);
            };
            if head.is("ENDSEC") {
                return Ok(Stop::EndSec);
            }
            if head.is("EOF") {
                return Ok(Stop::Eof);
            }
            if in_block && head.is("ENDBLK") {
                return Ok(Stop::EndBlk);
            }
            if in_block && head.is("BLOCK") {
                return Ok(Stop::Block(head));
            }
            self.entity(head, out)?;
        }
    }

    /// The BLOCK record in `buf`: name, base point.
    pub fn block_head(&self, head: Tag<'a>) -> Result<Block<'a>, ReadError> {
        let mut name: &[u8] = b"";
        let mut base = DVec3::ZERO;
        let ctx = Ctx { kind: b"BLOCK", handle: None, index: 0 };
        for t in &self.buf {
            match t.code {
                2 => name = t.text(),
                3 if name.is_empty() => name = t.text(),
                10 => base.x = self.coord(t, &ctx)?,
                20 => base.y = self.coord(t, &ctx)?,
                30 => base.z = self.coord(t, &ctx)?,
                _ => {}
            }
        }
        Ok(Block { name, base, pos: head.pos, ents: Vec::new() })
    }

    fn err(&self, pos: usize, entity: String, what: String) -> ReadError {
        let place = if self.tags.binary() {
            format!("at byte offset {}", pos.saturating_sub(1))
        } else {
            format!("line {pos}")
        };
        ReadError {
            file: self.file.into(),
            line: Some(pos),
            entity: Some(entity),
            message: format!("{place}: {what}"),
        }
    }

    /// A coordinate value: a finite number.
    fn coord(&self, t: &Tag<'a>, ctx: &Ctx<'a>) -> Result<f64, ReadError> {
        match t.number() {
            Some(x) if x.is_finite() => Ok(x),
            Some(_) => Err(self.err(
                t.pos,
                ctx.label(),
                format!(
                    "group {} is '{}': coordinates must be finite numbers (NaN and infinity are not \
                     allowed); fix the value or delete the entity",
                    t.code,
                    value_text(t)
                ),
            )),
            None => Err(self.err(
                t.pos,
                ctx.label(),
                format!(
                    "group {} is '{}', not a number; fix the value or delete the entity",
                    t.code,
                    value_text(t)
                ),
            )),
        }
    }

    /// An integer value (flags, counts, indices).
    fn int(&self, t: &Tag<'a>, ctx: &Ctx<'a>) -> Result<i64, ReadError> {
        t.int().ok_or_else(|| {
            self.err(
                t.pos,
                ctx.label(),
                format!(
                    "group {} is '{}', not an integer; fix the value or delete the entity",
                    t.code,
                    value_text(t)
                ),
            )
        })
    }

    /// Dispatches one record.
    pub fn entity(&mut self, head: Tag<'a>, out: &mut Vec<Ent<'a>>) -> Result<(), ReadError> {
        self.count += 1;
        let kind = head.text();
        let index = self.count;
        let handle = self.buf.iter().find(|t| t.code == 5).map(Tag::text);
        let ctx = Ctx { kind, handle, index };
        let mut paper = false;
        for t in &self.buf {
            if t.code == 67 {
                paper = self.int(t, &ctx)? == 1;
            }
        }
        // Types are upper case in practice; fold only when needed (no allocation).
        let upper: std::borrow::Cow<'_, [u8]> = if kind.iter().any(u8::is_ascii_lowercase) {
            kind.to_ascii_uppercase().into()
        } else {
            kind.into()
        };
        let geom = match upper.as_ref() {
            b"POINT" => Geom::Point(self.point(&ctx)?),
            b"LINE" => self.line(&ctx)?,
            b"3DFACE" => self.face(&ctx, head.pos)?,
            b"LWPOLYLINE" => self.lwpolyline(&ctx, head.pos)?,
            b"MESH" => self.mesh(&ctx, head.pos)?,
            b"INSERT" => self.insert(&ctx)?,
            b"POLYLINE" => self.polyline(&ctx, head.pos)?,
            // Closing records met on their own: nothing to read.
            b"SEQEND" => return Ok(()),
            b"VERTEX" => {
                self.notes.add("vertex", || {
                    (Some(head.pos), Some(ctx.label()), "a VERTEX outside any POLYLINE was ignored".into())
                });
                return Ok(());
            }
            _ => Geom::Skip,
        };
        out.push(Ent { kind, handle, index, pos: head.pos, paper, geom });
        Ok(())
    }

    fn point(&self, ctx: &Ctx<'a>) -> Result<DVec3, ReadError> {
        let mut p = DVec3::ZERO;
        for t in &self.buf {
            match t.code {
                10 => p.x = self.coord(t, ctx)?,
                20 => p.y = self.coord(t, ctx)?,
                30 => p.z = self.coord(t, ctx)?,
                _ => {}
            }
        }
        Ok(p)
    }

    fn line(&self, ctx: &Ctx<'a>) -> Result<Geom<'a>, ReadError> {
        let (mut a, mut b) = (DVec3::ZERO, DVec3::ZERO);
        for t in &self.buf {
            match t.code {
                10 => a.x = self.coord(t, ctx)?,
                20 => a.y = self.coord(t, ctx)?,
                30 => a.z = self.coord(t, ctx)?,
                11 => b.x = self.coord(t, ctx)?,
                21 => b.y = self.coord(t, ctx)?,
                31 => b.z = self.coord(t, ctx)?,
                _ => {}
            }
        }
        Ok(Geom::Line(a, b))
    }

    fn face(&self, ctx: &Ctx<'a>, _pos: usize) -> Result<Geom<'a>, ReadError> {
        let mut c = [DVec3::ZERO; 4];
        let mut fourth = false;
        for t in &self.buf {
            let (i, axis) = match t.code {
                10..=13 => (t.code - 10, 0),
                20..=23 => (t.code - 20, 1),
                30..=33 => (t.code - 30, 2),
                _ => continue,
            };
            fourth |= i == 3;
            let v = self.coord(t, ctx)?;
            c[i as usize][axis] = v;
        }
        if !fourth {
            c[3] = c[2];
        }
        Ok(Geom::Face { tri: c[3] == c[2], c })
    }

    fn extrusion(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Option<[[f64; 3]; 3]>, ReadError> {
        let mut n = DVec3::Z;
        for t in &self.buf {
            match t.code {
                210 => n.x = self.coord(t, ctx)?,
                220 => n.y = self.coord(t, ctx)?,
                230 => n.z = self.coord(t, ctx)?,
                _ => {}
            }
        }
        if n == DVec3::Z {
            return Ok(None);
        }
        match ocs_axes(n) {
            Some(m) => Ok(Some(m)),
            None => {
                let label = ctx.label();
                self.notes.add("extrusion", || {
                    (
                        Some(pos),
                        Some(label),
                        format!(
                            "extrusion direction (groups 210/220/230) ({}, {}, {}) has no length: \
                             (0, 0, 1) was used",
                            n.x, n.y, n.z
                        ),
                    )
                });
                Ok(None)
            }
        }
    }

    fn lwpolyline(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
        let mut elevation = 0.0;
        let mut declared: Option<i64> = None;
        let mut closed = false;
        let mut pts: Vec<DVec3> = Vec::new();
        let mut marker = false;
        let mut stray_y = false;
        let mut vertex_z = false;
        let mut bulge = false;
        let mut have_y = true;
        for t in &self.buf {
            match t.code {
                100 if t.is("AcDbPolyline") => marker = true,
                38 => elevation = self.coord(t, ctx)?,
                90 => declared = Some(self.int(t, ctx)?),
                70 => closed = self.int(t, ctx)? & 1 != 0,
                10 => {
                    stray_y |= !have_y;
                    pts.push(DVec3::new(self.coord(t, ctx)?, 0.0, f64::NAN));
                    have_y = false;
                }
                20 => match pts.last_mut() {
                    Some(p) if !have_y => {
                        p.y = self.coord(t, ctx)?;
                        have_y = true;
                    }
                    _ => stray_y = true,
                },
                30 => {
                    if let Some(p) = pts.last_mut() {
                        p.z = self.coord(t, ctx)?;
                        vertex_z = true;
                    }
                }
                42 => bulge |= self.coord(t, ctx)? != 0.0,
                _ => {}
            }
        }
        stray_y |= !have_y;
        let ocs = self.extrusion(ctx, pos)?;
        for p in &mut pts {
            if p.z.is_nan() {
                p.z = elevation;
            }
            if let Some(m) = &ocs {
                *p = to_wcs(m, *p);
            }
        }
        let label = ctx.label();
        let has_subclasses = self.buf.iter().any(|t| t.code == 100);
        if !marker {
            self.notes.add("lwpoly-marker", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    format!(
                        "LWPOLYLINE without its 'AcDbPolyline' subclass marker{}: read anyway, its \
                         vertices taken from groups 10/20",
                        if has_subclasses { "" } else { " (a writer that omits subclass markers)" }
                    ),
                )
            });
        }
        if vertex_z {
            self.notes.add("lwpoly-z", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    "LWPOLYLINE has a group 30 (z) per vertex, which is not standard DXF (z is the \
                     elevation, group 38): the vertex z values were used"
                        .into(),
                )
            });
        }
        if stray_y {
            self.notes.add("lwpoly-y", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    "LWPOLYLINE vertices and y values (groups 10 and 20) do not pair up: a vertex \
                     without its y was read with y = 0, a y without its vertex was ignored; \
                     check the vertices"
                        .into(),
                )
            });
        }
        if let Some(n) = declared.filter(|&n| n != pts.len() as i64) {
            let found = pts.len();
            self.notes.add("lwpoly-count", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    format!(
                        "LWPOLYLINE declares {n} vertices (group 90) but has {found}: all {found} were read"
                    ),
                )
            });
        }
        if bulge {
            self.note_bulge(pos, &label);
        }
        Ok(Geom::Poly { pts, closed })
    }

    fn note_bulge(&mut self, pos: usize, label: &str) {
        self.notes.add("bulge", || {
            (
                Some(pos),
                Some(label.to_string()),
                "polyline with arc segments (bulge, group 42): its vertices were kept and the arcs \
                 read as straight segments"
                    .into(),
            )
        });
    }

    fn mesh(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
        // Geometry codes count only after the AcDbSubDMesh marker (AcDbEntity uses 92 for
        // proxy graphics); a file without subclass markers is read from the start.
        let start = self.buf.iter().position(|t| t.code == 100 && t.is("AcDbSubDMesh")).map_or(0, |i| i + 1);
        let mut verts: Vec<DVec3> = Vec::new();
        let mut list: Vec<i64> = Vec::new();
        let mut want_v: Option<usize> = None;
        let mut want_f: Option<usize> = None;
        let mut comp = 0usize;
        let mut cur = DVec3::ZERO;
        let mut in_faces = false;
        let mut in_verts = false;
        let mut short = false;
        let tags = &self.buf[start..];
        let mut i = 0;
        while i < tags.len() {
            let t = &tags[i];
            i += 1;
            match t.code {
                92 if want_v.is_none() => {
                    let n = self.int(t, ctx)?;
                    let n = usize::try_from(n).map_err(|_| {
                        self.err(
                            t.pos,
                            ctx.label(),
                            format!("vertex count (group 92) is {n}; fix the entity"),
                        )
                    })?;
                    verts.reserve(n.min(tags.len()));
                    want_v = Some(n);
                    in_verts = n > 0;
                }
                10 | 20 | 30 if in_verts => {
                    let axis = ((t.code - 10) / 10) as usize;
                    if axis != comp {
                        short = true;
                    }
                    cur[axis] = self.coord(t, ctx)?;
                    comp = axis + 1;
                    if comp == 3 {
                        verts.push(cur);
                        cur = DVec3::ZERO;
                        comp = 0;
                        in_verts = want_v.is_some_and(|n| verts.len() < n);
                    }
                }
                93 if want_f.is_none() => {
                    in_verts = false;
                    let n = self.int(t, ctx)?;
                    let n = usize::try_from(n).map_err(|_| {
                        self.err(
                            t.pos,
                            ctx.label(),
                            format!("face list size (group 93) is {n}; fix the entity"),
                        )
                    })?;
                    list.reserve(n.min(tags.len()));
                    want_f = Some(n);
                    in_faces = n > 0;
                }
                90 if in_faces => {
                    list.push(self.int(t, ctx)?);
                    in_faces = want_f.is_some_and(|n| list.len() < n);
                }
                _ => {
                    in_faces = false;
                    in_verts = false;
                }
            }
        }
        let label = ctx.label();
        if want_v.is_some_and(|n| n != verts.len()) || short || want_f.is_some_and(|n| n != list.len()) {
            let (nv, nf) = (verts.len(), list.len());
            let (dv, df) = (want_v.unwrap_or(0), want_f.unwrap_or(0));
            self.notes.add("mesh-count", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    format!(
                        "MESH declares {dv} vertices and a face list of {df} values but holds {nv} \
                         vertices and {nf} values: what is there was read; check the entity"
                    ),
                )
            });
        }
        // The face list: n, then n 0-based vertex indices; fan-triangulated.
        let mut tris = Vec::new();
        let mut faces = 0;
        let mut k = 0;
        let nv = verts.len() as i64;
        while k < list.len() {
            let n = list[k];
            k += 1;
            let face = faces;
            faces += 1;
            let Some(n) = usize::try_from(n).ok().filter(|&n| k + n <= list.len()) else {
                let left = list.len() - k;
                self.notes.add("mesh-face", || {
                    (
                        Some(pos),
                        Some(format!("{label} face {face}")),
                        format!("MESH face {face} claims {n} vertices but the face list has {left} values left: the rest of the list was ignored"),
                    )
                });
                break;
            };
            let idx = &list[k..k + n];
            k += n;
            if n < 3 {
                self.notes.add("mesh-short", || {
                    (
                        Some(pos),
                        Some(format!("{label} face {face}")),
                        format!("MESH face {face} has {n} vertices (fewer than 3): skipped"),
                    )
                });
                continue;
            }
            if let Some(&bad) = idx.iter().find(|&&j| j < 0 || j >= nv) {
                self.notes.add("mesh-index", || {
                    (
                        Some(pos),
                        Some(format!("{label} face {face}")),
                        format!("MESH face {face} uses vertex index {bad}, outside 0..{nv}: face skipped"),
                    )
                });
                continue;
            }
            for w in 1..n - 1 {
                tris.push([idx[0] as u32, idx[w] as u32, idx[w + 1] as u32]);
            }
        }
        Ok(Geom::Mesh { verts, tris, faces })
    }

    fn insert(&self, ctx: &Ctx<'a>) -> Result<Geom<'a>, ReadError> {
        let mut ins = Insert {
            block: b"",
            at: DVec3::ZERO,
            scale: DVec3::ONE,
            rotation: 0.0,
            extrusion: DVec3::Z,
            cols: 1,
            rows: 1,
            col_spacing: 0.0,
            row_spacing: 0.0,
        };
        for t in &self.buf {
            match t.code {
                2 => ins.block = t.text(),
                10 => ins.at.x = self.coord(t, ctx)?,
                20 => ins.at.y = self.coord(t, ctx)?,
                30 => ins.at.z = self.coord(t, ctx)?,
                41 => ins.scale.x = self.coord(t, ctx)?,
                42 => ins.scale.y = self.coord(t, ctx)?,
                43 => ins.scale.z = self.coord(t, ctx)?,
                44 => ins.col_spacing = self.coord(t, ctx)?,
                45 => ins.row_spacing = self.coord(t, ctx)?,
                50 => ins.rotation = self.coord(t, ctx)?,
                70 => ins.cols = self.int(t, ctx)?.clamp(1, i64::from(u32::MAX)) as u32,
                71 => ins.rows = self.int(t, ctx)?.clamp(1, i64::from(u32::MAX)) as u32,
                210 => ins.extrusion.x = self.coord(t, ctx)?,
                220 => ins.extrusion.y = self.coord(t, ctx)?,
                230 => ins.extrusion.z = self.coord(t, ctx)?,
                _ => {}
            }
        }
        Ok(Geom::Insert(Box::new(ins)))
    }

    fn vertex(&self, ctx: &Ctx<'a>, pos: usize) -> Result<Vertex<'a>, ReadError> {
        let mut v = Vertex { p: DVec3::ZERO, flags: 0, idx: [0; 4], bulge: false, pos, handle: None };
        for t in &self.buf {
            match t.code {
                5 => v.handle = Some(t.text()),
                10 => v.p.x = self.coord(t, ctx)?,
                20 => v.p.y = self.coord(t, ctx)?,
                30 => v.p.z = self.coord(t, ctx)?,
                42 => v.bulge |= self.coord(t, ctx)? != 0.0,
                70 => v.flags = self.int(t, ctx)?,
                71..=74 => v.idx[(t.code - 71) as usize] = self.int(t, ctx)?,
                _ => {}
            }
        }
        Ok(v)
    }

    /// POLYLINE and its VERTEX ... SEQEND records.
    fn polyline(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
        let mut flags = 0;
        let (mut m, mut n) = (0, 0);
        let mut elevation = 0.0;
        for t in &self.buf {
            match t.code {
                70 => flags = self.int(t, ctx)?,
                71 => m = self.int(t, ctx)?,
                72 => n = self.int(t, ctx)?,
                30 => elevation = self.coord(t, ctx)?,
                _ => {}
            }
        }
        let ocs = self.extrusion(ctx, pos)?;
        let label = ctx.label();
        let mut verts: Vec<Vertex<'a>> = Vec::new();
        loop {
            match self.peek()? {
                Some(t) if t.is("VERTEX") => {
                    let Some(head) = self.next_record()? else {
                        break;
                    };
                    let handle = self.buf.iter().find(|t| t.code == 5).map(Tag::text);
                    let vctx = Ctx { kind: b"VERTEX", handle, index: ctx.index };
                    verts.push(self.vertex(&vctx, head.pos)?);
                }
                Some(t) if t.is("SEQEND") => {
                    self.next_record()?;
                    break;
                }
                other => {
                    let next = other.map(|t| shown(t.text()));
                    self.notes.add("seqend", || {
                        (
                            Some(pos),
                            Some(label.clone()),
                            match next {
                                Some(next) => format!("POLYLINE is not closed by SEQEND ({next} follows its vertices): read its {} vertices", verts.len()),
                                None => format!("POLYLINE is not closed by SEQEND (the file ends): read its {} vertices; the file may be truncated", verts.len()),
                            },
                        )
                    });
                    break;
                }
            }
        }
        if flags & 64 != 0 {
            return Ok(self.polyface(&label, pos, &verts));
        }
        if flags & 16 != 0 {
            return Ok(self.polymesh(&label, pos, &verts, m, n, flags));
        }
        let closed = flags & 1 != 0;
        if verts.is_empty() {
            self.notes.add("poly-empty", || {
                (Some(pos), Some(label.clone()), "POLYLINE without vertices: nothing to read".into())
            });
        }
        if verts.iter().any(|v| v.bulge) && flags & 8 == 0 {
            self.note_bulge(pos, &label);
        }
        if flags & 8 != 0 {
            // 3D polyline in WCS; a spline-fit one lists its frame control points (flag
            // 16) beside the fitted vertices: keep the fitted curve.
            let spline = flags & 4 != 0 && verts.iter().any(|v| v.flags & 16 == 0);
            let pts = verts.iter().filter(|v| !(spline && v.flags & 16 != 0)).map(|v| v.p).collect();
            return Ok(Geom::Poly { pts, closed });
        }
        // 2D polyline: OCS x y, z = the vertex's own z when it has one (many writers put
        // the contour height there), else the polyline's elevation.
        let mut differs = false;
        let pts = verts
            .iter()
            .map(|v| {
                let z = if v.p.z != 0.0 {
                    differs |= elevation != 0.0 && v.p.z != elevation;
                    v.p.z
                } else {
                    elevation
                };
                let p = DVec3::new(v.p.x, v.p.y, z);
                match &ocs {
                    Some(m) => to_wcs(m, p),
                    None => p,
                }
            })
            .collect();
        if differs {
            self.notes.add("poly-z", || {
                (
                    Some(pos),
                    Some(label.clone()),
                    format!(
                        "2D POLYLINE with elevation {elevation} has vertices at other heights: the \
                         vertex heights were kept"
                    ),
                )
            });
        }
        Ok(Geom::Poly { pts, closed })
    }

    fn polyface(&mut self, label: &str, pos: usize, verts: &[Vertex<'a>]) -> Geom<'a> {
        // Vertex records carry flags 128 + 64, face records 128 alone.
        let is_face = |v: &Vertex<'_>| v.flags & 128 != 0 && v.flags & 64 == 0;
        let points: Vec<DVec3> = verts.iter().filter(|v| !is_face(v)).map(|v| v.p).collect();
        let nv = points.len() as i64;
        let mut tris = Vec::new();
        let mut faces = 0;
        for v in verts.iter().filter(|v| is_face(v)) {
            faces += 1;
            let face = faces;
            let fl = || match v.handle {
                Some(h) => format!("{label} face {face} (VERTEX #{})", shown(h)),
                None => format!("{label} face {face}"),
            };
            let idx: Vec<i64> = v.idx.iter().map(|i| i.abs()).filter(|&i| i != 0).collect();
            if let Some(&bad) = idx.iter().find(|&&i| i > nv) {
                self.notes.add("pface-index", || {
                    (
                        Some(v.pos),
                        Some(fl()),
                        format!("polyface face {face} uses vertex {bad}, but the mesh has {nv} vertices: face skipped"),
                    )
                });
                continue;
            }
            let mut idx: Vec<u32> = idx.iter().map(|&i| (i - 1) as u32).collect();
            if idx.len() == 4 && idx[3] == idx[2] {
                idx.pop();
            }
            if idx.len() < 3 {
                let k = idx.len();
                self.notes.add("pface-short", || {
                    (
                        Some(v.pos),
                        Some(fl()),
                        format!("polyface face {face} has {k} vertices (an edge, not a face): skipped"),
                    )
                });
                continue;
            }
            tris.push([idx[0], idx[1], idx[2]]);
            if idx.len() == 4 {
                tris.push([idx[0], idx[2], idx[3]]);
            }
        }
        let _ = pos;
        Geom::Mesh { verts: points, tris, faces }
    }

    fn polymesh(
        &mut self,
        label: &str,
        pos: usize,
        verts: &[Vertex<'a>],
        m: i64,
        n: i64,
        flags: i64,
    ) -> Geom<'a> {
        let have = verts.len() as i64;
        let grid = m.checked_mul(n).filter(|&g| m >= 1 && n >= 1 && g <= MAX_GRID);
        let Some(grid) = grid.filter(|&g| g <= have) else {
            self.notes.add("pmesh-size", || {
                (
                    Some(pos),
                    Some(label.into()),
                    format!("polygon mesh of M x N = {m} x {n} vertices has {have} vertices: its faces were skipped and its vertices kept as points"),
                )
            });
            return Geom::Mesh { verts: verts.iter().map(|v| v.p).collect(), tris: Vec::new(), faces: 0 };
        };
        if grid < have {
            self.notes.add("pmesh-extra", || {
                (
                    Some(pos),
                    Some(label.into()),
                    format!("polygon mesh of M x N = {m} x {n} has {have} vertices: the first {grid} were used (the rest is a smoothed surface)"),
                )
            });
        }
        let (m, n) = (m as usize, n as usize);
        let pts: Vec<DVec3> = verts.iter().take(grid as usize).map(|v| v.p).collect();
        let closed_m = flags & 1 != 0 && m > 2;
        let closed_n = flags & 32 != 0 && n > 2;
        let at = |i: usize, j: usize| ((i % m) * n + (j % n)) as u32;
        let mut tris = Vec::new();
        let mut faces = 0;
        let rows = if closed_m { m } else { m - 1 };
        let cols = if closed_n { n } else { n - 1 };
        for i in 0..rows {
            for j in 0..cols {
                let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
                tris.push([a, b, c]);
                tris.push([a, c, d]);
                faces += 1;
            }
        }
        Geom::Mesh { verts: pts, tris, faces }
    }
}

/// An entity's type, handle and ordinal, for messages.
struct Ctx<'a> {
    kind: &'a [u8],
    handle: Option<&'a [u8]>,
    index: usize,
}

impl Ctx<'_> {
    fn label(&self) -> String {
        label(self.kind, self.handle, self.index)
    }
}

fn value_text(t: &Tag<'_>) -> String {
    match t.val {
        Val::Str(s) => shown(s),
        Val::F64(x) => format!("{x}"),
        Val::Int(i) => format!("{i}"),
        Val::Bytes(_) => "binary data".into(),
    }
}

/// The OCS axes (columns x, y, z) of extrusion direction `n` by AutoCAD's arbitrary
/// axis algorithm; `None` for a zero or non-finite direction.
pub(super) fn ocs_axes(n: DVec3) -> Option<[[f64; 3]; 3]> {
    let len = n.length();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let n = n / len;
    let ax =
        if n.x.abs() < 1.0 / 64.0 && n.y.abs() < 1.0 / 64.0 { DVec3::Y.cross(n) } else { DVec3::Z.cross(n) };
    let ax = ax.normalize();
    let ay = n.cross(ax).normalize();
    Some([ax.to_array(), ay.to_array(), n.to_array()])
}

/// OCS point -> WCS with axes from [`ocs_axes`].
pub(super) fn to_wcs(m: &[[f64; 3]; 3], p: DVec3) -> DVec3 {
    DVec3::from(m[0]) * p.x + DVec3::from(m[1]) * p.y + DVec3::from(m[2]) * p.z
}
