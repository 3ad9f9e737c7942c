//! Polylines: LWPOLYLINE, and POLYLINE with its VERTEX ... SEQEND records (3D polyline,
//! 2D polyline in its OCS, polyface mesh, M x N polygon mesh).

use super::curves::fill_bulges;
use super::entity::{Ctx, Geom, Parser};
use super::ocs::to_wcs;
use super::tags::Tag;
use crate::geom::DVec3;
use crate::read::{ReadError, shown};

/// A polyline VERTEX as read.
struct Vertex<'a> {
    p: DVec3,
    flags: i64,
    idx: [i64; 4],
    bulge: f64,
    pos: usize,
    handle: Option<&'a [u8]>,
}

/// Upper bound of the vertices a polygon mesh may declare (M x N), to refuse nonsense
/// before allocating.
const MAX_GRID: i64 = 1 << 28;

impl<'a> Parser<'a> {
    pub(super) fn lwpolyline(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
        let mut elevation = 0.0;
        let mut declared: Option<i64> = None;
        let mut closed = false;
        let mut pts: Vec<DVec3> = Vec::new();
        let mut marker = false;
        let mut stray_y = false;
        let mut vertex_z = false;
        let mut bulges: Vec<f64> = Vec::new();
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
                42 => {
                    let b = self.coord(t, ctx)?;
                    if !pts.is_empty() {
                        bulges.resize(pts.len(), 0.0);
                        bulges[pts.len() - 1] = b;
                    }
                }
                _ => {}
            }
        }
        stray_y |= !have_y;
        let ocs = self.extrusion(ctx, pos)?;
        for p in &mut pts {
            if p.z.is_nan() {
                p.z = elevation;
            }
        }
        let bulge = bulges.iter().any(|&b| b != 0.0);
        let vertices = pts.len();
        if bulge && let Some(tol) = self.chord {
            pts = fill_bulges(&pts, &bulges, closed, tol);
        }
        if let Some(m) = &ocs {
            for p in &mut pts {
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
        if let Some(n) = declared.filter(|&n| n != vertices as i64) {
            let found = vertices;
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
        if bulge && self.chord.is_none() {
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
                 read as straight segments (give a chord tolerance to follow the arcs)"
                    .into(),
            )
        });
    }

    fn vertex(&self, ctx: &Ctx<'a>, pos: usize) -> Result<Vertex<'a>, ReadError> {
        let mut v = Vertex { p: DVec3::ZERO, flags: 0, idx: [0; 4], bulge: 0.0, pos, handle: None };
        for t in &self.buf {
            match t.code {
                5 => v.handle = Some(t.text()),
                10 => v.p.x = self.coord(t, ctx)?,
                20 => v.p.y = self.coord(t, ctx)?,
                30 => v.p.z = self.coord(t, ctx)?,
                42 => v.bulge = self.coord(t, ctx)?,
                70 => v.flags = self.int(t, ctx)?,
                71..=74 => v.idx[(t.code - 71) as usize] = self.int(t, ctx)?,
                _ => {}
            }
        }
        Ok(v)
    }

    /// POLYLINE and its VERTEX ... SEQEND records.
    pub(super) fn polyline(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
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
        let bulged = verts.iter().any(|v| v.bulge != 0.0) && flags & 8 == 0;
        if bulged && self.chord.is_none() {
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
        let mut pts: Vec<DVec3> = verts
            .iter()
            .map(|v| {
                let z = if v.p.z != 0.0 {
                    differs |= elevation != 0.0 && v.p.z != elevation;
                    v.p.z
                } else {
                    elevation
                };
                DVec3::new(v.p.x, v.p.y, z)
            })
            .collect();
        if bulged && let Some(tol) = self.chord {
            let bulges: Vec<f64> = verts.iter().map(|v| v.bulge).collect();
            pts = fill_bulges(&pts, &bulges, closed, tol);
        }
        if let Some(m) = &ocs {
            for p in &mut pts {
                *p = to_wcs(m, *p);
            }
        }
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
