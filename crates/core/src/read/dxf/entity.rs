//! DXF records -> entities in their block's (or the world's) coordinates.
//!
//! A record is a `0` tag and the tags that follow it up to the next `0`. The parser
//! turns each supported entity into [`Geom`] right away, applying the entity's own
//! object coordinate system (OCS), so that blocks can be instanced by INSERT later.

use super::notes::Notes;
use super::ocs::ocs_axes;
use super::tags::{Tag, Tags, Val};
use crate::geom::DVec3;
use crate::progress::{Progress, Stage};
use crate::read::ReadError;
use crate::read::{MAX_COORDINATE, shown};

/// Geometry of one entity, in the coordinates of the block (or model space) it is in.
#[derive(Debug)]
pub(super) enum Geom<'a> {
    /// POINT.
    Point(DVec3),
    /// LINE.
    Line(DVec3, DVec3),
    /// Polyline vertices (LWPOLYLINE, 2D and 3D POLYLINE).
    Poly { pts: Vec<DVec3>, closed: bool },
    /// 3DFACE corners: the first `n` are the distinct ones, in order (a repeated
    /// corner makes a triangle; fewer than 3 is no face).
    Face { c: [DVec3; 4], n: usize },
    /// ARC, CIRCLE, ELLIPSE, SPLINE as points at the chord tolerance; `None` when no
    /// tolerance was given (the curve is counted and skipped).
    Curve { pts: Option<Vec<DVec3>> },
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

pub(super) struct Parser<'a> {
    pub file: &'a str,
    tags: Tags<'a>,
    pub(super) peeked: Option<Tag<'a>>,
    /// The tags of the current record (after its `0` tag).
    pub buf: Vec<Tag<'a>>,
    pub notes: Notes,
    count: usize,
    records: usize,
    /// Chord tolerance for curves (`None`: curves are skipped).
    pub chord: Option<f64>,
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
            records: 0,
            chord: None,
        })
    }

    pub(super) fn peek(&mut self) -> Result<Option<Tag<'a>>, ReadError> {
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
    pub fn skip_section(&mut self, progress: &mut dyn Progress) -> Result<Stop<'a>, ReadError> {
        loop {
            self.tick(progress);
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

    /// Entities up to ENDSEC / EOF (and ENDBLK / BLOCK when `in_block`), each handed to
    /// `sink` as soon as it is parsed.
    pub fn entities(
        &mut self,
        sink: &mut dyn FnMut(Ent<'a>) -> Result<(), ReadError>,
        in_block: bool,
        progress: &mut dyn Progress,
    ) -> Result<Stop<'a>, ReadError> {
        loop {
            self.tick(progress);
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
            if let Some(ent) = self.entity(head)? {
                sink(ent)?;
            }
        }
    }

    /// Reports how far the parse has come (90 % of the read; the rest is emission),
    /// every 4096 records.
    fn tick(&mut self, progress: &mut dyn Progress) {
        self.records += 1;
        if self.records.is_multiple_of(4096) {
            progress.report(Stage::Read, 0.9 * self.tags.offset() as f64 / self.tags.len().max(1) as f64);
        }
    }

    /// An error at the end of the bytes: the file ended inside `what`.
    pub fn truncated(&self, what: &str) -> ReadError {
        let pos = self.tags.pos();
        let place =
            if self.tags.binary() { format!("at byte offset {}", pos - 1) } else { format!("line {pos}") };
        ReadError {
            file: self.file.into(),
            line: Some(pos),
            entity: None,
            message: format!(
                "{place}: the file ends inside {what}, without its ENDSEC: it is truncated (or was cut \
                 while copying); export it again"
            ),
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

    pub(super) fn err(&self, pos: usize, entity: String, what: String) -> ReadError {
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
    pub(super) fn coord(&self, t: &Tag<'a>, ctx: &Ctx<'a>) -> Result<f64, ReadError> {
        match t.number() {
            Some(x) if x.is_finite() && x.abs() <= MAX_COORDINATE => Ok(x),
            Some(x) if x.is_finite() => Err(self.err(
                t.pos,
                ctx.label(),
                format!(
                    "group {} is {x:e}: beyond +-{MAX_COORDINATE:e}, larger than any survey; the \
                     value is damaged: fix it or delete the entity",
                    t.code
                ),
            )),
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
    pub(super) fn int(&self, t: &Tag<'a>, ctx: &Ctx<'a>) -> Result<i64, ReadError> {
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

    /// Parses one record (`None`: nothing to keep, e.g. a lone SEQEND).
    pub fn entity(&mut self, head: Tag<'a>) -> Result<Option<Ent<'a>>, ReadError> {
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
            b"ARC" => self.arc_or_circle(&ctx, head.pos, false)?,
            b"CIRCLE" => self.arc_or_circle(&ctx, head.pos, true)?,
            b"ELLIPSE" => self.ellipse(&ctx)?,
            b"SPLINE" => self.spline(&ctx, head.pos)?,
            // Closing records met on their own: nothing to read.
            b"SEQEND" => return Ok(None),
            b"VERTEX" => {
                self.notes.add("vertex", || {
                    (Some(head.pos), Some(ctx.label()), "a VERTEX outside any POLYLINE was ignored".into())
                });
                return Ok(None);
            }
            _ => Geom::Skip,
        };
        Ok(Some(Ent { kind, handle, index, pos: head.pos, paper, geom }))
    }

    pub(super) fn extrusion(
        &mut self,
        ctx: &Ctx<'a>,
        pos: usize,
    ) -> Result<Option<[[f64; 3]; 3]>, ReadError> {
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
}

/// An entity's type, handle and ordinal, for messages.
pub(super) struct Ctx<'a> {
    pub kind: &'a [u8],
    pub handle: Option<&'a [u8]>,
    pub index: usize,
}

impl Ctx<'_> {
    pub fn label(&self) -> String {
        label(self.kind, self.handle, self.index)
    }
}

pub(super) fn value_text(t: &Tag<'_>) -> String {
    match t.val {
        Val::Str(s) => shown(s),
        Val::F64(x) => format!("{x}"),
        Val::Int(i) => format!("{i}"),
        Val::Bytes(_) => "binary data".into(),
    }
}
