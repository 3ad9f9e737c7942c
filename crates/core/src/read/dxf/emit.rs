//! Entities -> [`Survey`]: model space as it is, INSERTs expanded recursively with their
//! full transform, 3DFACE corners merged where exactly equal, zero-area triangles
//! dropped, unsupported entities counted.

use std::collections::HashMap;

use glam::{DAffine3, DMat3};

use super::entity::{Block, Ent, Geom, Insert};
use super::notes::Notes;
use super::ocs::ocs_axes;
use crate::geom::DVec3;
use crate::read::ReadError;
use crate::read::shown;
use crate::survey::Survey;

/// Deepest nesting of INSERTs followed.
pub(super) const MAX_DEPTH: usize = 32;
/// Most block instances one file may expand to (MINSERT cells count one each).
pub(super) const MAX_INSTANCES: u64 = 1_000_000;
/// Most vertices INSERT expansion may produce.
pub(super) const MAX_EXPANDED: usize = 20_000_000;

/// Block definitions by upper-case name.
pub(super) type Blocks<'a> = HashMap<Vec<u8>, Block<'a>>;

pub(super) struct Emitter<'a> {
    file: &'a str,
    binary: bool,
    pub survey: Survey,
    pub notes: Notes,
    /// 3DFACE corners by their bits, so faces sharing a corner share the vertex.
    corners: HashMap<[u64; 3], u32>,
    stack: Vec<&'a [u8]>,
    instances: u64,
    expanded: usize,
    /// Block instances and vertices one instance of a block expands to.
    costs: HashMap<Vec<u8>, (u64, u64)>,
}

impl<'a> Emitter<'a> {
    pub fn new(file: &'a str, binary: bool, notes: Notes) -> Self {
        Emitter {
            file,
            binary,
            survey: Survey { name: file.into(), ..Survey::default() },
            notes,
            corners: HashMap::new(),
            stack: Vec::new(),
            instances: 0,
            expanded: 0,
            costs: HashMap::new(),
        }
    }

    fn place(&self, pos: usize) -> String {
        if self.binary { format!("at byte offset {}", pos.saturating_sub(1)) } else { format!("line {pos}") }
    }

    fn error(&self, pos: usize, entity: String, what: String) -> ReadError {
        ReadError {
            file: self.file.into(),
            line: Some(pos),
            entity: Some(entity),
            message: format!("{}: {what}", self.place(pos)),
        }
    }

    fn index(&self) -> Result<u32, ReadError> {
        u32::try_from(self.survey.vertices.len()).map_err(|_| ReadError {
            file: self.file.into(),
            line: None,
            entity: None,
            message: "more than 4,294,967,295 vertices: split the file".into(),
        })
    }

    /// Adds one vertex (transformed), returning its index.
    fn push(&mut self, p: DVec3, xf: Option<&DAffine3>, ent: &Ent<'a>) -> Result<u32, ReadError> {
        let p = match xf {
            Some(m) => {
                let q = m.transform_point3(p);
                if !q.is_finite() {
                    return Err(self.error(
                        ent.pos,
                        ent.label(),
                        "an INSERT's transform (scale, spacing or nesting) makes this entity's \
                         coordinates overflow to infinity; fix the block scales"
                            .into(),
                    ));
                }
                self.expanded += 1;
                q
            }
            None => p,
        };
        let i = self.index()?;
        self.survey.vertices.push(p);
        Ok(i)
    }

    /// A 3DFACE corner, merged with an exactly equal earlier corner.
    fn corner(&mut self, p: DVec3, xf: Option<&DAffine3>, ent: &Ent<'a>) -> Result<u32, ReadError> {
        let q = match xf {
            Some(m) => m.transform_point3(p),
            None => p,
        };
        // +0.0 turns -0.0 into 0.0 so both merge.
        let key = [(q.x + 0.0).to_bits(), (q.y + 0.0).to_bits(), (q.z + 0.0).to_bits()];
        if let Some(&i) = self.corners.get(&key) {
            return Ok(i);
        }
        let i = self.push(p, xf, ent)?;
        self.corners.insert(key, i);
        Ok(i)
    }

    /// Adds triangle `t` unless it has no area (then counts it in a warning).
    fn triangle(&mut self, t: [u32; 3], flip: bool, ent: &Ent<'a>) {
        let v = &self.survey.vertices;
        let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
        if (b - a).cross(c - a) == DVec3::ZERO {
            let (pos, lab) = (ent.pos, ent.label());
            let kind = shown(ent.kind);
            self.notes.add("zero-area", || {
                (
                    Some(pos),
                    Some(lab),
                    format!("dropped a zero-area triangle of a {kind} (corners coincide or lie on a line)"),
                )
            });
            return;
        }
        self.survey.triangles.push(if flip { [t[0], t[2], t[1]] } else { t });
    }

    fn segments(&mut self, n: usize, closed: bool) {
        if n >= 2 {
            self.survey.counts.segments += n - 1 + usize::from(closed && n > 2);
        }
    }

    /// Emits `ents` under transform `xf` (`None`: model space, no transform).
    pub fn emit(
        &mut self,
        blocks: &Blocks<'a>,
        ents: &[Ent<'a>],
        xf: Option<&DAffine3>,
        flip: bool,
        depth: usize,
    ) -> Result<(), ReadError> {
        for ent in ents {
            if ent.paper && depth == 0 {
                self.notes.paper();
                self.survey.counts.skipped += 1;
                continue;
            }
            match &ent.geom {
                Geom::Point(p) => {
                    self.push(*p, xf, ent)?;
                    self.survey.counts.points += 1;
                }
                Geom::Line(a, b) => {
                    self.push(*a, xf, ent)?;
                    self.push(*b, xf, ent)?;
                    self.survey.counts.segments += 1;
                }
                Geom::Poly { pts, closed } => {
                    self.survey.vertices.reserve(pts.len());
                    for p in pts {
                        self.push(*p, xf, ent)?;
                    }
                    self.segments(pts.len(), *closed);
                }
                Geom::Face { c, n } => {
                    self.survey.counts.faces += 1;
                    let mut k = [0u32; 4];
                    for (i, p) in c.iter().take((*n).max(1)).enumerate() {
                        k[i] = self.corner(*p, xf, ent)?;
                    }
                    match n {
                        4 => {
                            self.triangle([k[0], k[1], k[2]], flip, ent);
                            self.triangle([k[0], k[2], k[3]], flip, ent);
                        }
                        3 => self.triangle([k[0], k[1], k[2]], flip, ent),
                        // Two or one distinct corners: no area (noted by `triangle`).
                        _ => self.triangle([k[0], k[1], k[1]], flip, ent),
                    }
                }
                Geom::Curve { pts } => {
                    self.survey.counts.curves += 1;
                    match pts {
                        Some(pts) => {
                            self.survey.vertices.reserve(pts.len());
                            for p in pts {
                                self.push(*p, xf, ent)?;
                            }
                        }
                        None => {
                            self.notes.skip_curve(ent.kind);
                            self.survey.counts.skipped += 1;
                        }
                    }
                }
                Geom::Mesh { verts, tris, faces } => {
                    self.survey.counts.faces += faces;
                    let first = self.index()?;
                    self.survey.vertices.reserve(verts.len());
                    for p in verts {
                        self.push(*p, xf, ent)?;
                    }
                    for t in tris {
                        self.triangle([first + t[0], first + t[1], first + t[2]], flip, ent);
                    }
                }
                Geom::Insert(ins) => self.insert(blocks, ent, ins, xf, flip, depth)?,
                Geom::Skip => {
                    self.notes.skip(ent.kind);
                    self.survey.counts.skipped += 1;
                }
            }
            if depth > 0 && self.expanded > MAX_EXPANDED {
                return Err(self.error(
                    ent.pos,
                    ent.label(),
                    format!(
                        "INSERT expansion produces more than {MAX_EXPANDED} vertices (blocks nested \
                         or arrayed too often): explode the blocks in the CAD program or simplify them"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn insert(
        &mut self,
        blocks: &Blocks<'a>,
        ent: &Ent<'a>,
        ins: &Insert<'a>,
        xf: Option<&DAffine3>,
        flip: bool,
        depth: usize,
    ) -> Result<(), ReadError> {
        let name = shown(ins.block);
        let lab = ent.label();
        let pos = ent.pos;
        let key = ins.block.to_ascii_uppercase();
        let Some(block) = blocks.get(&key) else {
            self.notes.add("no-block", || {
                (
                    Some(pos),
                    Some(lab),
                    format!("INSERT of block '{name}', which is not defined in the file: skipped"),
                )
            });
            self.survey.counts.skipped += 1;
            return Ok(());
        };
        if self.stack.iter().any(|b| b.eq_ignore_ascii_case(ins.block)) {
            self.notes.add("cycle", || {
                (Some(pos), Some(lab), format!("block '{name}' inserts itself (directly or through other blocks): that INSERT was skipped"))
            });
            self.survey.counts.skipped += 1;
            return Ok(());
        }
        if depth >= MAX_DEPTH {
            self.notes.add("depth", || {
                (
                    Some(pos),
                    Some(lab),
                    format!("INSERT of '{name}' is nested more than {MAX_DEPTH} blocks deep: skipped"),
                )
            });
            self.survey.counts.skipped += 1;
            return Ok(());
        }
        let cells = u64::from(ins.cols) * u64::from(ins.rows);
        if depth == 0 {
            // Refuse an expansion too large before doing any of it.
            let mut visiting = vec![key.clone()];
            let (n, v) = self.cost(blocks, &key, &mut visiting);
            let (n, v) = (cells.saturating_mul(n.saturating_add(1)), cells.saturating_mul(v));
            if self.instances.saturating_add(n) > MAX_INSTANCES || v > MAX_EXPANDED as u64 {
                return Err(self.error(
                    pos,
                    lab,
                    format!(
                        "INSERT of '{name}' expands to {n} block instances and {v} vertices (more than \
                         {MAX_INSTANCES} instances or {MAX_EXPANDED} vertices: blocks nested or arrayed \
                         too often): explode the blocks in the CAD program or simplify them"
                    ),
                ));
            }
        }
        self.instances += cells;
        if self.instances > MAX_INSTANCES {
            return Err(self.error(
                pos,
                lab,
                format!(
                    "INSERT expansion needs more than {MAX_INSTANCES} block instances (this one is \
                     a {} x {} array): explode the blocks in the CAD program or simplify them",
                    ins.cols, ins.rows
                ),
            ));
        }
        let axes = if ins.extrusion == DVec3::Z {
            DMat3::IDENTITY
        } else if let Some(m) = ocs_axes(ins.extrusion) {
            DMat3::from_cols_array_2d(&m)
        } else {
            self.notes.add("extrusion", || {
                (
                    Some(pos),
                    Some(lab.clone()),
                    "INSERT extrusion direction (groups 210/220/230) has no length: (0, 0, 1) was used"
                        .into(),
                )
            });
            DMat3::IDENTITY
        };
        let outer = DAffine3::from_mat3(axes)
            * DAffine3::from_translation(ins.at)
            * DAffine3::from_rotation_z(ins.rotation.to_radians());
        let inner = DAffine3::from_scale(ins.scale) * DAffine3::from_translation(-block.base);
        self.stack.push(block.name);
        for r in 0..ins.rows {
            for c in 0..ins.cols {
                let offset = DVec3::new(f64::from(c) * ins.col_spacing, f64::from(r) * ins.row_spacing, 0.0);
                let local = outer * DAffine3::from_translation(offset) * inner;
                let m = match xf {
                    Some(p) => *p * local,
                    None => local,
                };
                let mirrored = m.matrix3.determinant() < 0.0;
                self.emit(blocks, &block.ents, Some(&m), flip ^ mirrored, depth + 1)?;
            }
        }
        self.stack.pop();
        Ok(())
    }

    /// (instances, vertices) one instance of block `key` expands to, saturating;
    /// cycles and nesting past [`MAX_DEPTH`] count nothing (they are skipped). Linear in
    /// the size of the BLOCKS section thanks to the memo.
    fn cost(&mut self, blocks: &Blocks<'a>, key: &[u8], visiting: &mut Vec<Vec<u8>>) -> (u64, u64) {
        if let Some(&c) = self.costs.get(key) {
            return c;
        }
        let Some(block) = blocks.get(key) else {
            return (0, 0);
        };
        let (mut n, mut v) = (0u64, 0u64);
        for ent in &block.ents {
            let verts = match &ent.geom {
                Geom::Point(_) => 1,
                Geom::Line(..) => 2,
                Geom::Poly { pts, .. } => pts.len() as u64,
                Geom::Face { .. } => 4,
                Geom::Mesh { verts, .. } => verts.len() as u64,
                Geom::Curve { pts } => pts.as_ref().map_or(0, |p| p.len() as u64),
                Geom::Skip => 0,
                Geom::Insert(ins) => {
                    let child = ins.block.to_ascii_uppercase();
                    if visiting.contains(&child) || visiting.len() > MAX_DEPTH {
                        continue;
                    }
                    visiting.push(child.clone());
                    let (cn, cv) = self.cost(blocks, &child, visiting);
                    visiting.pop();
                    let cells = u64::from(ins.cols) * u64::from(ins.rows);
                    n = n.saturating_add(cells.saturating_mul(cn.saturating_add(1)));
                    cells.saturating_mul(cv)
                }
            };
            v = v.saturating_add(verts);
        }
        // Memoized even where a cycle was cut below (then the figure depends a little on
        // the path): it only bounds the work, and emission counts instances itself.
        self.costs.insert(key.to_vec(), (n, v));
        (n, v)
    }
}
