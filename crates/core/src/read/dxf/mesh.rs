//! MESH (AutoCAD's subdivision mesh, level 0): vertices and a face list.

use super::entity::{Ctx, Geom, Parser};
use crate::geom::DVec3;
use crate::read::ReadError;

impl<'a> Parser<'a> {
    pub(super) fn mesh(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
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
}
