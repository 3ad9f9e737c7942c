//! The one-record entities: POINT, LINE, 3DFACE, INSERT.

use super::entity::{Ctx, Geom, Insert, Parser};
use crate::geom::DVec3;
use crate::read::ReadError;

impl<'a> Parser<'a> {
    pub(super) fn point(&self, ctx: &Ctx<'a>) -> Result<DVec3, ReadError> {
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

    pub(super) fn line(&self, ctx: &Ctx<'a>) -> Result<Geom<'a>, ReadError> {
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

    pub(super) fn face(&self, ctx: &Ctx<'a>, _pos: usize) -> Result<Geom<'a>, ReadError> {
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
        // Writers make triangles by repeating a corner: the 4th as the 3rd (AutoCAD),
        // the 4th as the 1st, or any other. Keep each corner once, in order.
        let mut distinct = [DVec3::ZERO; 4];
        let mut n = 0;
        for p in c {
            if !distinct[..n].contains(&p) {
                distinct[n] = p;
                n += 1;
            }
        }
        Ok(Geom::Face { c: distinct, n })
    }

    pub(super) fn insert(&self, ctx: &Ctx<'a>) -> Result<Geom<'a>, ReadError> {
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
}
