//! Quake III `.map` writer (q3map2 / NetRadiant brush format, or Valve 220 for
//! TrenchBroom and ericw-tools) and a small reader of Quake III and Valve 220 `.map` text.
//!
//! A side line is
//! `( x y z ) ( x y z ) ( x y z ) TEXTURE 0 0 0 0.5 0.5 CONTENTS 0 0`, the points
//! clockwise seen from outside (as [`Side::points`](crate::solid::Side) already are),
//! CONTENTS `134217728` (detail) on every side of a detail brush and `0` otherwise.
//! In Valve 220 ([`MapFormat::Valve220`], `"mapversion" "220"` in worldspawn) the same
//! points are followed by `TEXTURE [ ux uy uz 0 ] [ vx vy vz 0 ] 0 0.5 0.5 CONTENTS 0 0`:
//! U and V are unit axes in the side's plane (the Quake base axes of its normal,
//! projected onto it), so the texture lies along the face; the trailing flags are the
//! ones q3map2 reads after a Valve 220 side (`ParseRawBrush`: the detail bit).
//!
//! Brushes are formatted in fixed-size chunks in parallel and concatenated in order,
//! so the bytes do not depend on the number of threads.

use super::num::{DECIMALS, FAST_LIMIT, MAX_LEN, push_f64, push_usize, write_f64};
use super::torque::text::texture_axes;
use super::{MapFormat, MapOptions};
use crate::geom::{DVec3, Plane};
use crate::solid::{Brush, BrushSource, Level, Side, Surface, botclip};
use rayon::prelude::*;

/// The q3map2 content flag of detail brushes (`CONTENTS_DETAIL`).
pub const CONTENTS_DETAIL: u32 = 134_217_728;

/// Shader of never-seen sides.
pub const CAULK: &str = "common/caulk";
/// The bots' floor's texture (`solid::botclip`): only bspc sees it.
pub const BOTCLIP: &str = "common/botclip";

/// Brushes formatted per parallel task (about 300 kB of text: stays in cache).
/// Chunks are concatenated in order, so the output never depends on the thread count.
const CHUNK: usize = 512;

/// Chunks per thread in one wave of [`push_brushes`].
const WAVE_PER_THREAD: usize = 4;

/// The Quake III `.map` text of `level`.
///
/// Worldspawn first (`classname`, then `level.worldspawn`, then every brush), then
/// each point entity (`classname` first, then its keys).
pub fn write_map(level: &Level, opts: &MapOptions) -> Vec<u8> {
    write_map_as(level, opts, MapFormat::Quake3)
}

/// The `.map` text of `level` in `format`: the same brushes, entities and keys;
/// Valve 220 adds `"mapversion" "220"` to worldspawn and writes texture axes.
pub fn write_map_as(level: &Level, opts: &MapOptions, format: MapFormat) -> Vec<u8> {
    let prisms = level.brushes.iter().filter(|b| b.source.is_surface()).count();
    let reserve = level.brushes.iter().filter(|b| b.source == BrushSource::Reserve).count();
    let hull = level.brushes.len() - prisms - reserve;
    let detail = level.brushes.iter().filter(|b| b.detail).count() - reserve;

    let mut head = Vec::with_capacity(1024);
    head.extend_from_slice(b"// Quarry level: ");
    push_usize(&mut head, level.brushes.len());
    head.extend_from_slice(b" brushes (");
    push_usize(&mut head, prisms);
    head.extend_from_slice(b" prisms");
    if detail == prisms {
        head.extend_from_slice(b" detail");
    } else {
        head.extend_from_slice(b", ");
        push_usize(&mut head, detail);
        head.extend_from_slice(b" detail");
    }
    head.extend_from_slice(b", ");
    push_usize(&mut head, hull);
    head.extend_from_slice(b" hull structural");
    if reserve > 0 {
        head.extend_from_slice(b", ");
        push_usize(&mut head, reserve);
        head.extend_from_slice(b" hidden prisms of bspc's plane reserve");
    }
    if !level.bot_clip.is_empty() {
        head.extend_from_slice(b"; the prisms in a ");
        head.extend_from_slice(botclip::SURFACE_ENTITY.as_bytes());
        head.extend_from_slice(b", bspc reads the bots' floor of ");
        push_usize(&mut head, level.bot_clip.len());
        head.extend_from_slice(b" botclip brushes");
    }
    head.extend_from_slice(b"), units: 1 file unit = ");
    push_f64(&mut head, level.units.scale);
    head.extend_from_slice(b" map units, origin ");
    push_xyz(&mut head, DVec3::from_array(level.units.origin));
    head.extend_from_slice(b"\n{\n");
    push_key(&mut head, "classname", "worldspawn");
    if format == MapFormat::Valve220 {
        push_key(&mut head, "mapversion", "220");
    }
    for (k, v) in &level.worldspawn {
        if k != "classname" && !(k == "mapversion" && format == MapFormat::Valve220) {
            push_key(&mut head, k, v);
        }
    }

    let tails = SideTails::new(opts, format);

    let mut tail = Vec::with_capacity(256 * (level.entities.len() + 1));
    tail.extend_from_slice(b"}\n");
    // With a bots' floor the surface's brushes go in an entity bspc does not read
    // (solid::botclip) and the floor in worldspawn.
    let split = level.brushes.iter().position(|b| !b.source.is_surface()).unwrap_or(level.brushes.len());
    let (surface, rest) = level.brushes.split_at(split);
    let pendulum = !level.bot_clip.is_empty();
    let mut entity_head = Vec::new();
    if pendulum {
        entity_head.extend_from_slice(b"{\n");
        push_key(&mut entity_head, "classname", botclip::SURFACE_ENTITY);
        for (k, v) in botclip::SURFACE_ENTITY_KEYS {
            push_key(&mut entity_head, k, v);
        }
        // q3map2 reads `_lightmapscale` per entity: without worldspawn's the prisms'
        // lightmaps would be at scale 1 (pdal_1.2's 256: light 170 s instead of 7).
        for (k, v) in level.worldspawn.iter().filter(|(k, _)| k == "_lightmapscale") {
            push_key(&mut entity_head, k, v);
        }
    }
    for e in &level.entities {
        tail.extend_from_slice(b"{\n");
        push_key(&mut tail, "classname", &e.classname);
        for (k, v) in &e.keys {
            if k != "classname" {
                push_key(&mut tail, k, v);
            }
        }
        tail.extend_from_slice(b"}\n");
    }

    // Reserve an upper bound of the size once: untouched capacity costs nothing,
    // while growing a 100 MB buffer would copy it. The excess is returned at the end.
    let bound = brushes_bound(&level.brushes, &tails) + brushes_bound(&level.bot_clip, &tails);
    let mut out = Vec::with_capacity(head.len() + bound + entity_head.len() + tail.len() + 2);
    out.extend_from_slice(&head);
    if pendulum {
        push_brushes(&mut out, rest, &tails);
        push_brushes(&mut out, &level.bot_clip, &tails);
        out.extend_from_slice(b"}\n");
        out.extend_from_slice(&entity_head);
        push_brushes(&mut out, surface, &tails);
        out.extend_from_slice(&tail);
    } else {
        push_brushes(&mut out, &level.brushes, &tails);
        out.extend_from_slice(&tail);
    }
    out.shrink_to_fit();
    out
}

/// Append every brush. Brushes are formatted in fixed chunks of [`CHUNK`] in
/// parallel (`par_chunks`), a wave of chunks at a time into buffers reused from
/// wave to wave (warm in cache, no fresh pages); while one wave is formatted the
/// previous one is appended to `out` in order. The bytes are the same for any
/// thread count. With one thread the brushes are formatted straight into `out`.
fn push_brushes(out: &mut Vec<u8>, brushes: &[Brush], tails: &SideTails) {
    let threads = rayon::current_num_threads();
    if threads <= 1 || brushes.len() <= CHUNK {
        for b in brushes {
            push_brush(out, b, tails);
        }
        return;
    }
    let per_wave = threads * WAVE_PER_THREAD;
    let mut cur: Vec<Vec<u8>> = vec![Vec::new(); per_wave];
    let mut prev: Vec<Vec<u8>> = vec![Vec::new(); per_wave];
    let mut prev_used = 0;
    for wave in brushes.chunks(CHUNK * per_wave) {
        rayon::join(
            || {
                for buf in &prev[..prev_used] {
                    out.extend_from_slice(buf);
                }
            },
            || {
                wave.par_chunks(CHUNK).zip(cur.par_iter_mut()).for_each(|(chunk, buf)| {
                    buf.clear();
                    for b in chunk {
                        push_brush(buf, b, tails);
                    }
                });
            },
        );
        std::mem::swap(&mut cur, &mut prev);
        prev_used = wave.len().div_ceil(CHUNK);
    }
    for buf in &prev[..prev_used] {
        out.extend_from_slice(buf);
    }
}

/// An upper bound of the bytes [`push_brushes`] writes: every number as long as the
/// longest coordinate's integer part allows.
fn brushes_bound(brushes: &[Brush], tails: &SideTails) -> usize {
    let (sides, max_abs) = brushes
        .par_iter()
        .map(|b| {
            let m = b
                .sides
                .iter()
                .flat_map(|s| s.points.iter())
                .fold(0.0_f64, |m, p| m.max(p.abs().max_element()));
            (b.sides.len(), m)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
    let number = if max_abs.is_finite() && max_abs < FAST_LIMIT {
        // sign + integer digits + '.' + decimals
        let mut digits = 1;
        let mut x = max_abs.round() as u64;
        while x >= 10 {
            x /= 10;
            digits += 1;
        }
        2 + digits + DECIMALS as usize
    } else {
        MAX_LEN
    };
    sides * (9 * number + 21 + tails.max_len()) + brushes.len() * 4
}

/// The texture-and-flags end of a side line for each surface, for structural and
/// detail brushes: ` TEXTURE 0 0 0 0.5 0.5 CONTENTS 0 0\n`; in Valve 220 the texture
/// and the flags, with the axes written between them for each side.
struct SideTails {
    /// Indexed by `[detail as usize][surface index]`.
    tails: [[Vec<u8>; 4]; 2],
    /// Valve 220: ` TEXTURE` by surface, and ` 0 0.5 0.5 CONTENTS 0 0\n` by detail.
    valve: Option<ValveTails>,
}

/// Valve 220's side tails: ` TEXTURE` by surface, the rest by detail.
type ValveTails = ([Vec<u8>; 4], [Vec<u8>; 2]);

/// The longest `[ ux uy uz 0 ] [ vx vy vz 0 ]` (unit axes: `-0.1234` at most each).
const VALVE_AXES_LEN: usize = 2 * (4 + 3 * 8 + 2 + 1);

/// Valve 220 texture scale, map units a texel (the Quake III writer's 0.5).
pub const VALVE_SCALE: f64 = 0.5;

impl SideTails {
    fn new(opts: &MapOptions, format: MapFormat) -> SideTails {
        let mut tails = Self::quake(opts);
        let valve = (format == MapFormat::Valve220).then(|| {
            let tex = |t: &str| {
                let mut v = b" ".to_vec();
                v.extend_from_slice(texture_token(t).as_bytes());
                v
            };
            let end = |contents: u32| {
                let mut t = b" 0 ".to_vec();
                push_f64(&mut t, VALVE_SCALE);
                t.push(b' ');
                push_f64(&mut t, VALVE_SCALE);
                t.push(b' ');
                push_usize(&mut t, contents as usize);
                t.extend_from_slice(b" 0 0\n");
                t
            };
            ([tex(&opts.texture), tex(CAULK), tex(&opts.sky), tex(BOTCLIP)], [end(0), end(CONTENTS_DETAIL)])
        });
        if let Some((tex, end)) = &valve {
            // Only the lengths of the Quake tails are used from here on.
            for (d, row) in tails.tails.iter_mut().enumerate() {
                for (s, t) in row.iter_mut().enumerate() {
                    t.clear();
                    t.resize(tex[s].len() + VALVE_AXES_LEN + end[d].len(), b' ');
                }
            }
        }
        SideTails { tails: tails.tails, valve }
    }

    fn quake(opts: &MapOptions) -> SideTails {
        let make = |texture: &str, contents: u32| {
            let mut t = Vec::with_capacity(64);
            t.extend_from_slice(b" ");
            t.extend_from_slice(texture_token(texture).as_bytes());
            t.extend_from_slice(b" 0 0 0 0.5 0.5 ");
            push_usize(&mut t, contents as usize);
            t.extend_from_slice(b" 0 0\n");
            t
        };
        let row = |contents: u32| {
            [
                make(&opts.texture, contents),
                make(CAULK, contents),
                make(&opts.sky, contents),
                make(BOTCLIP, contents),
            ]
        };
        SideTails { tails: [row(0), row(CONTENTS_DETAIL)], valve: None }
    }

    fn max_len(&self) -> usize {
        self.tails.iter().flatten().map(Vec::len).max().unwrap_or(0)
    }

    #[inline]
    fn get(&self, detail: bool, surface: Surface) -> &[u8] {
        &self.tails[usize::from(detail)][surface_index(surface)]
    }

    /// Append the end of a side line after its points.
    #[inline]
    fn push(&self, out: &mut Vec<u8>, detail: bool, side: &Side) {
        let Some((tex, end)) = &self.valve else {
            out.extend_from_slice(self.get(detail, side.surface));
            return;
        };
        out.extend_from_slice(&tex[surface_index(side.surface)]);
        let (u, v) = match Plane::from_map_points(&side.points) {
            Some(p) => valve_axes(p.normal),
            None => (DVec3::X, DVec3::NEG_Y),
        };
        for a in [u, v] {
            out.extend_from_slice(b" [ ");
            for c in a.to_array() {
                push_f64(out, c);
                out.push(b' ');
            }
            out.extend_from_slice(b"0 ]");
        }
        out.extend_from_slice(&end[usize::from(detail)]);
    }
}

#[inline]
fn surface_index(surface: Surface) -> usize {
    match surface {
        Surface::Visible => 0,
        Surface::Hidden => 1,
        Surface::Sky => 2,
        Surface::BotClip => 3,
    }
}

/// Valve 220 texture axes of a side with unit normal `normal`: the Quake base axes
/// of the normal (`torque::text::texture_axes`) projected onto the side's plane and
/// made orthonormal, U first, V turned the way the base V points.
pub fn valve_axes(normal: DVec3) -> (DVec3, DVec3) {
    let (bu, bv) = texture_axes(normal);
    let u = (bu - normal * bu.dot(normal)).normalize();
    let v = normal.cross(u);
    let v = if v.dot(bv) < 0.0 { -v } else { v };
    (u, v)
}

/// A texture name as one bare token (spaces and quotes would break the line).
fn texture_token(name: &str) -> String {
    let t: String =
        name.chars().map(|c| if c.is_whitespace() || c == '"' || c.is_control() { '_' } else { c }).collect();
    if t.is_empty() { CAULK.to_string() } else { t }
}

#[inline]
fn push_brush(out: &mut Vec<u8>, b: &Brush, tails: &SideTails) {
    out.extend_from_slice(b"{\n");
    for s in &b.sides {
        push_points(out, &s.points, DVec3::ZERO);
        tails.push(out, b.detail, s);
    }
    out.extend_from_slice(b"}\n");
}

/// `( x y z ) ( x y z ) ( x y z )` of `points - shift`, no trailing space.
#[inline]
pub(crate) fn push_points(out: &mut Vec<u8>, points: &[DVec3; 3], shift: DVec3) {
    // 9 numbers of at most MAX_LEN bytes plus 21 bytes of brackets and spaces.
    let mut line = [0u8; 9 * MAX_LEN + 32];
    let mut pos = 0;
    for p in points {
        let p = *p - shift;
        line[pos] = b'(';
        line[pos + 1] = b' ';
        pos += 2;
        for c in [p.x, p.y, p.z] {
            match write_f64(&mut line, pos, c) {
                Some(end) => pos = end,
                None => {
                    // Not in a valid level: flush and take the slow path.
                    out.extend_from_slice(&line[..pos]);
                    push_f64(out, c);
                    pos = 0;
                }
            }
            line[pos] = b' ';
            pos += 1;
        }
        line[pos] = b')';
        line[pos + 1] = b' ';
        pos += 2;
    }
    out.extend_from_slice(&line[..pos - 1]);
}

fn push_xyz(out: &mut Vec<u8>, p: DVec3) {
    push_f64(out, p.x);
    out.push(b' ');
    push_f64(out, p.y);
    out.push(b' ');
    push_f64(out, p.z);
}

/// `"key" "value"\n`. The format has no escapes: `"` becomes `'` and line breaks
/// become spaces.
pub(crate) fn push_key(out: &mut Vec<u8>, key: &str, value: &str) {
    out.push(b'"');
    push_clean(out, key);
    out.extend_from_slice(b"\" \"");
    push_clean(out, value);
    out.extend_from_slice(b"\"\n");
}

fn push_clean(out: &mut Vec<u8>, s: &str) {
    for c in s.chars() {
        match c {
            '"' => out.push(b'\''),
            '\n' | '\r' | '\t' => out.push(b' '),
            c => {
                let mut b = [0u8; 4];
                out.extend_from_slice(c.encode_utf8(&mut b).as_bytes());
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------

/// A `.map` file as read by [`parse_map`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParsedMap {
    /// Entities in file order (worldspawn is normally the first).
    pub entities: Vec<ParsedEntity>,
}

/// One entity: its keys in order and its brushes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParsedEntity {
    /// Key/value pairs in file order.
    pub keys: Vec<(String, String)>,
    /// Brushes in file order.
    pub brushes: Vec<ParsedBrush>,
}

/// One brush.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParsedBrush {
    /// Sides in file order.
    pub sides: Vec<ParsedSide>,
}

/// One brush side.
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedSide {
    /// The three plane points as written.
    pub points: [DVec3; 3],
    /// Texture (shader) name.
    pub texture: String,
    /// Every number after the texture, in order; Valve 220's `[ ]` are skipped, so a
    /// Quake III side has 8 (`0 0 0 0.5 0.5 CONTENTS 0 0`) and a Valve 220 side 11
    /// (`ux uy uz uoff vx vy vz voff rot sx sy`), 14 with q3map2's flags after them.
    pub numbers: Vec<f64>,
}

impl ParsedSide {
    /// The plane as q3map2 reads it (normal out of the brush).
    pub fn plane(&self) -> Option<Plane> {
        Plane::from_map_points(&self.points)
    }
}

impl ParsedEntity {
    /// The value of the first `key`, if any.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.keys.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// The `classname`, if any.
    pub fn classname(&self) -> Option<&str> {
        self.get("classname")
    }
}

impl ParsedMap {
    /// The first entity whose classname is `worldspawn`.
    pub fn worldspawn(&self) -> Option<&ParsedEntity> {
        self.entities.iter().find(|e| e.classname() == Some("worldspawn"))
    }

    /// Brushes of every entity.
    pub fn brush_count(&self) -> usize {
        self.entities.iter().map(|e| e.brushes.len()).sum()
    }

    /// Sides of every brush of every entity.
    pub fn side_count(&self) -> usize {
        self.entities.iter().flat_map(|e| &e.brushes).map(|b| b.sides.len()).sum()
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Tok<'a> {
    Open,
    Close,
    LParen,
    RParen,
    LBracket,
    RBracket,
    Quoted(&'a str),
    Word(&'a str),
}

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

impl<'a> Lexer<'a> {
    /// The next token and its line, `None` at the end.
    fn next(&mut self) -> Result<Option<(Tok<'a>, usize)>, String> {
        let b = self.text.as_bytes();
        loop {
            while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                if b[self.pos] == b'\n' {
                    self.line += 1;
                }
                self.pos += 1;
            }
            if self.pos + 1 < b.len() && b[self.pos] == b'/' && b[self.pos + 1] == b'/' {
                while self.pos < b.len() && b[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        if self.pos >= b.len() {
            return Ok(None);
        }
        let line = self.line;
        let c = b[self.pos];
        let single = match c {
            b'{' => Some(Tok::Open),
            b'}' => Some(Tok::Close),
            b'(' => Some(Tok::LParen),
            b')' => Some(Tok::RParen),
            b'[' => Some(Tok::LBracket),
            b']' => Some(Tok::RBracket),
            _ => None,
        };
        if let Some(t) = single {
            self.pos += 1;
            return Ok(Some((t, line)));
        }
        if c == b'"' {
            let start = self.pos + 1;
            let mut end = start;
            while end < b.len() && b[end] != b'"' {
                if b[end] == b'\n' {
                    return Err(format!("line {line}: unterminated quoted string"));
                }
                end += 1;
            }
            if end >= b.len() {
                return Err(format!("line {line}: unterminated quoted string"));
            }
            self.pos = end + 1;
            return Ok(Some((Tok::Quoted(&self.text[start..end]), line)));
        }
        let start = self.pos;
        while self.pos < b.len()
            && !b[self.pos].is_ascii_whitespace()
            && !matches!(b[self.pos], b'{' | b'}' | b'(' | b')' | b'[' | b']' | b'"')
        {
            self.pos += 1;
        }
        Ok(Some((Tok::Word(&self.text[start..self.pos]), line)))
    }
}

struct Parser<'a> {
    lex: Lexer<'a>,
    peeked: Option<Option<(Tok<'a>, usize)>>,
}

impl<'a> Parser<'a> {
    fn peek(&mut self) -> Result<Option<(Tok<'a>, usize)>, String> {
        if self.peeked.is_none() {
            self.peeked = Some(self.lex.next()?);
        }
        Ok(self.peeked.flatten())
    }

    fn bump(&mut self) -> Result<Option<(Tok<'a>, usize)>, String> {
        match self.peeked.take() {
            Some(t) => Ok(t),
            None => self.lex.next(),
        }
    }

    /// The next token, or an error naming `what` at the end of the text.
    fn expect_any(&mut self, what: &str) -> Result<(Tok<'a>, usize), String> {
        self.bump()?.ok_or_else(|| format!("line {}: end of file, expected {what}", self.lex.line))
    }

    fn number(&mut self) -> Result<f64, String> {
        match self.expect_any("a number")? {
            (Tok::Word(w), line) => {
                w.parse::<f64>().map_err(|_| format!("line {line}: expected a number, found `{w}`"))
            }
            (t, line) => Err(format!("line {line}: expected a number, found {}", show(t))),
        }
    }

    fn point(&mut self) -> Result<DVec3, String> {
        match self.expect_any("`(`")? {
            (Tok::LParen, _) => {}
            (t, line) => return Err(format!("line {line}: expected `(`, found {}", show(t))),
        }
        let x = self.number()?;
        let y = self.number()?;
        let z = self.number()?;
        match self.expect_any("`)`")? {
            (Tok::RParen, _) => Ok(DVec3::new(x, y, z)),
            (t, line) => Err(format!("line {line}: expected `)` after a point, found {}", show(t))),
        }
    }

    fn side(&mut self) -> Result<ParsedSide, String> {
        let points = [self.point()?, self.point()?, self.point()?];
        let texture = match self.expect_any("a texture name")? {
            (Tok::Word(w) | Tok::Quoted(w), _) => w.to_string(),
            (t, line) => return Err(format!("line {line}: expected a texture name, found {}", show(t))),
        };
        let mut numbers = Vec::with_capacity(11);
        let mut in_bracket = false;
        let mut bracket_line = 0;
        loop {
            match self.peek()? {
                Some((Tok::Word(_), _)) => numbers.push(self.number()?),
                Some((Tok::LBracket, line)) if !in_bracket => {
                    self.bump()?;
                    in_bracket = true;
                    bracket_line = line;
                }
                Some((Tok::RBracket, _)) if in_bracket => {
                    self.bump()?;
                    in_bracket = false;
                }
                Some((t, line)) if in_bracket => {
                    return Err(format!("line {line}: expected a number or `]`, found {}", show(t)));
                }
                _ if in_bracket => {
                    return Err(format!("line {bracket_line}: `[` is never closed"));
                }
                _ => break,
            }
        }
        Ok(ParsedSide { points, texture, numbers })
    }

    fn brush(&mut self) -> Result<ParsedBrush, String> {
        let mut brush = ParsedBrush::default();
        loop {
            match self.peek()? {
                Some((Tok::LParen, _)) => brush.sides.push(self.side()?),
                Some((Tok::Close, _)) => {
                    self.bump()?;
                    return Ok(brush);
                }
                Some((Tok::Word(w), line)) if w == "brushDef" || w == "patchDef2" || w == "brushDef3" => {
                    return Err(format!("line {line}: `{w}` is not supported (only plain brushes)"));
                }
                Some((t, line)) => {
                    return Err(format!("line {line}: expected a brush side `(` or `}}`, found {}", show(t)));
                }
                None => return Err(format!("line {}: end of file inside a brush", self.lex.line)),
            }
        }
    }

    fn entity(&mut self) -> Result<ParsedEntity, String> {
        let mut e = ParsedEntity::default();
        loop {
            match self.expect_any("a key, `{` or `}`")? {
                (Tok::Quoted(k), line) => match self.expect_any("a value")? {
                    (Tok::Quoted(v), _) => e.keys.push((k.to_string(), v.to_string())),
                    (t, _) => {
                        return Err(format!(
                            "line {line}: key \"{k}\" has no quoted value, found {}",
                            show(t)
                        ));
                    }
                },
                (Tok::Open, _) => e.brushes.push(self.brush()?),
                (Tok::Close, _) => return Ok(e),
                (t, line) => {
                    return Err(format!("line {line}: expected a key, `{{` or `}}`, found {}", show(t)));
                }
            }
        }
    }
}

fn show(t: Tok<'_>) -> String {
    match t {
        Tok::Open => "`{`".into(),
        Tok::Close => "`}`".into(),
        Tok::LParen => "`(`".into(),
        Tok::RParen => "`)`".into(),
        Tok::LBracket => "`[`".into(),
        Tok::RBracket => "`]`".into(),
        Tok::Quoted(s) => format!("\"{s}\""),
        Tok::Word(w) => format!("`{w}`"),
    }
}

/// Read Quake III or Valve 220 `.map` text: entities with their keys and brushes.
///
/// # Errors
/// A message naming the (1-based) line where the text stops making sense.
pub fn parse_map(text: &str) -> Result<ParsedMap, String> {
    let mut p = Parser { lex: Lexer { text, pos: 0, line: 1 }, peeked: None };
    let mut map = ParsedMap::default();
    while let Some((t, line)) = p.bump()? {
        match t {
            Tok::Open => map.entities.push(p.entity()?),
            t => return Err(format!("line {line}: expected `{{` to start an entity, found {}", show(t))),
        }
    }
    Ok(map)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geom::Aabb;
    use crate::solid::{BrushSource, Entity, MapUnits, Side};

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// Three points on the face of the box `[lo, hi]` whose outward normal is the
    /// axis `n`, clockwise seen from outside: normalize((p2-p0) x (p1-p0)) = n.
    pub(crate) fn box_side(lo: DVec3, hi: DVec3, n: DVec3, surface: Surface) -> Side {
        let face = if n.max_element() > 0.0 { hi } else { lo };
        let p0 = (lo + hi) * 0.5 * (DVec3::ONE - n.abs()) + face * n.abs();
        // Two tangent axes with a x b = n; then p1 = p0 + b, p2 = p0 + a.
        let (a, b) = if n.x != 0.0 {
            (DVec3::Y, DVec3::Z)
        } else if n.y != 0.0 {
            (DVec3::Z, DVec3::X)
        } else {
            (DVec3::X, DVec3::Y)
        };
        let (a, b) = if a.cross(b).dot(n) > 0.0 { (a, b) } else { (b, a) };
        Side { points: [p0, p0 + b, p0 + a], surface }
    }

    pub(crate) fn cube(lo: DVec3, hi: DVec3, detail: bool, source: BrushSource, surface: Surface) -> Brush {
        let normals = [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
        Brush { sides: normals.iter().map(|&n| box_side(lo, hi, n, surface)).collect(), detail, source }
    }

    fn level(brushes: Vec<Brush>) -> Level {
        let mut bounds = Aabb::EMPTY;
        for b in &brushes {
            for s in &b.sides {
                for p in &s.points {
                    bounds.extend(*p);
                }
            }
        }
        Level {
            brushes,
            worldspawn: vec![("message".into(), "test \"pit\"".into())],
            entities: vec![
                Entity {
                    classname: "info_player_start".into(),
                    keys: vec![("origin".into(), "0 0 64".into())],
                },
                Entity {
                    classname: "light".into(),
                    keys: vec![("origin".into(), "8 8 8".into()), ("light".into(), "300".into())],
                },
            ],
            units: MapUnits { origin: [500000.25, 4200000.5, 120.0], scale: 32.0 },
            bounds,
            bot_clip: Vec::new(),
        }
    }

    fn unit_cube_level() -> Level {
        let mut b =
            cube(v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), true, BrushSource::Triangle(0), Surface::Visible);
        b.sides[1].surface = Surface::Hidden;
        b.sides[4].surface = Surface::Sky;
        let hull =
            cube(v(-64.0, -64.0, -80.0), v(64.0, 64.0, -64.0), false, BrushSource::Hull, Surface::Hidden);
        level(vec![b, hull])
    }

    fn parse(bytes: &[u8]) -> ParsedMap {
        let text = std::str::from_utf8(bytes).expect("utf-8");
        parse_map(text).expect("parses")
    }

    /// With a bots' floor the surface's brush goes in the func_pendulum and worldspawn
    /// holds the hull and the floor, all of the floor's sides in common/botclip.
    #[test]
    fn a_bots_floor_puts_the_surface_in_a_pendulum() {
        let mut lvl = unit_cube_level();
        lvl.worldspawn.push(("_lightmapscale".into(), "4".into()));
        lvl.bot_clip = vec![cube(
            v(0.0, 0.0, -4.0),
            v(1.0, 1.0, -3.0),
            true,
            BrushSource::Triangle(0),
            Surface::BotClip,
        )];
        let text = write_map(&lvl, &MapOptions::default());
        let map = parse(&text);
        let world = map.worldspawn().expect("worldspawn");
        assert_eq!(world.brushes.len(), 2);
        let pendulum = &map.entities[1];
        assert_eq!(pendulum.classname(), Some("func_pendulum"));
        assert_eq!(
            (pendulum.get("speed"), pendulum.get("dmg"), pendulum.get("_cs")),
            (Some("0"), Some("0"), Some("1"))
        );
        // q3map2 reads the lightmap scale per entity: the pendulum carries worldspawn's.
        assert_eq!(pendulum.get("_lightmapscale"), Some("4"));
        assert_eq!(pendulum.brushes.len(), 1);
        assert_eq!(map.entities[2].classname(), Some("info_player_start"));
        let text = std::str::from_utf8(&text).expect("utf-8");
        assert_eq!(text.matches("common/botclip").count(), 6);
        assert!(text.starts_with("// Quarry level: 2 brushes (1 prisms detail, 1 hull structural; the prisms in a func_pendulum, bspc reads the bots' floor of 1 botclip brushes)"), "{}", &text[..200]);
    }

    #[test]
    fn unit_cube_planes_point_outward() {
        let map = parse(&write_map(&unit_cube_level(), &MapOptions::default()));
        let world = &map.entities[0];
        let cube = &world.brushes[0];
        assert_eq!(cube.sides.len(), 6);
        let mut normals: Vec<DVec3> = cube.sides.iter().map(|s| s.plane().expect("plane").normal).collect();
        let expected = [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
        for (n, e) in normals.iter().zip(expected) {
            assert!((*n - e).length() < 1e-12, "{n} != {e}");
        }
        // Every plane has the cube's centre behind it.
        for s in &cube.sides {
            assert!(s.plane().expect("plane").distance(v(0.5, 0.5, 0.5)) < 0.0);
        }
        normals.dedup();
        assert_eq!(normals.len(), 6);
    }

    #[test]
    fn detail_flag_only_on_detail_brushes() {
        let map = parse(&write_map(&unit_cube_level(), &MapOptions::default()));
        let world = &map.entities[0];
        for s in &world.brushes[0].sides {
            assert_eq!(s.numbers, vec![0.0, 0.0, 0.0, 0.5, 0.5, CONTENTS_DETAIL as f64, 0.0, 0.0]);
        }
        for s in &world.brushes[1].sides {
            assert_eq!(s.numbers, vec![0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn textures_by_surface() {
        let opts = MapOptions { texture: "quarry/rock".into(), sky: "skies/blue".into() };
        let map = parse(&write_map(&unit_cube_level(), &opts));
        let world = &map.entities[0];
        let tex: Vec<&str> = world.brushes[0].sides.iter().map(|s| s.texture.as_str()).collect();
        assert_eq!(tex, ["quarry/rock", CAULK, "quarry/rock", "quarry/rock", "skies/blue", "quarry/rock"]);
        assert!(world.brushes[1].sides.iter().all(|s| s.texture == CAULK));
    }

    #[test]
    fn coordinates_round_trip() {
        let mut b =
            cube(v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), true, BrushSource::Triangle(0), Surface::Visible);
        let mut x: u64 = 12345;
        for s in &mut b.sides {
            for p in &mut s.points {
                for c in 0..3 {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    p[c] = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 131072.0;
                }
            }
        }
        let lv = level(vec![b.clone()]);
        let map = parse(&write_map(&lv, &MapOptions::default()));
        for (s, ps) in b.sides.iter().zip(&map.entities[0].brushes[0].sides) {
            for (p, q) in s.points.iter().zip(&ps.points) {
                assert!((*p - *q).abs().max_element() <= 0.5e-4 + 1e-9, "{p} vs {q}");
            }
        }
    }

    #[test]
    fn worldspawn_first_then_entities() {
        let bytes = write_map(&unit_cube_level(), &MapOptions::default());
        let text = std::str::from_utf8(&bytes).expect("utf-8");
        assert!(text.starts_with("// Quarry level: 2 brushes (1 prisms detail, 1 hull structural), units: 1 file unit = 32 map units, origin 500000.25 4200000.5 120\n{\n\"classname\" \"worldspawn\"\n"), "{}", &text[..200]);
        let map = parse(&bytes);
        assert_eq!(map.entities.len(), 3);
        assert_eq!(map.entities[0].keys[0], ("classname".into(), "worldspawn".into()));
        assert_eq!(map.entities[0].get("message"), Some("test 'pit'"));
        assert_eq!(map.entities[0].brushes.len(), 2);
        assert_eq!(map.entities[1].keys[0].0, "classname");
        assert_eq!(map.entities[1].classname(), Some("info_player_start"));
        assert_eq!(map.entities[1].get("origin"), Some("0 0 64"));
        assert_eq!(map.entities[2].classname(), Some("light"));
        assert_eq!(map.entities[2].keys[1], ("origin".into(), "8 8 8".into()));
        assert!(map.entities[1].brushes.is_empty());
        assert_eq!(map.brush_count(), 2);
        assert_eq!(map.worldspawn().map(|w| w.brushes.len()), Some(2));
    }

    pub(crate) fn many_brushes(n: usize) -> Level {
        let mut brushes = Vec::with_capacity(n);
        for i in 0..n {
            let x = (i % 400) as f64 * 3.3;
            let y = (i / 400) as f64 * 2.7;
            let h = (i as f64 * 0.37).sin() * 50.0;
            // A five-sided prism: triangle top (visible) and bottom, three walls.
            let a = v(x, y, h);
            let b = v(x + 3.3, y, h + 1.1);
            let c = v(x, y + 2.7, h - 0.7);
            let down = v(0.0, 0.0, -16.0);
            let sides = vec![
                Side { points: [a, c, b], surface: Surface::Visible },
                Side { points: [a + down, b + down, c + down], surface: Surface::Hidden },
                Side { points: [a, b, a + down], surface: Surface::Hidden },
                Side { points: [b, c, b + down], surface: Surface::Hidden },
                Side { points: [c, a, c + down], surface: Surface::Hidden },
            ];
            brushes.push(Brush { sides, detail: true, source: BrushSource::Triangle(i as u32) });
        }
        level(brushes)
    }

    #[test]
    fn same_bytes_for_any_thread_count() {
        let lv = many_brushes(20 * CHUNK + 17);
        let opts = MapOptions::default();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().expect("pool");
        let a = one.install(|| write_map(&lv, &opts));
        let b = four.install(|| write_map(&lv, &opts));
        assert_eq!(a, b);
        let map = parse(&a);
        assert_eq!(map.brush_count(), 20 * CHUNK + 17);
        assert_eq!(map.side_count(), 5 * (20 * CHUNK + 17));
    }

    #[test]
    fn reads_valve_220() {
        let text = "// comment\n{\n\"classname\" \"worldspawn\"\n\"mapversion\" \"220\"\n{\n( 0 0 1 ) ( 0 1 1 ) ( 1 0 1 ) NULL [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 0.5 0.5\n}\n}\n";
        let map = parse_map(text).expect("parses");
        let s = &map.entities[0].brushes[0].sides[0];
        assert_eq!(s.texture, "NULL");
        assert_eq!(s.numbers, vec![1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.5, 0.5]);
        assert!((s.plane().expect("plane").normal - DVec3::Z).length() < 1e-12);
    }

    /// Valve 220: the same brushes, sides and planes as the Quake III text (parsed back
    /// from both), `mapversion` 220, and texture axes that are unit, perpendicular and
    /// in the side's plane.
    #[test]
    fn valve_220_keeps_the_planes_and_lays_the_axes_along_each_face() {
        let mut lv = many_brushes(700);
        lv.brushes.extend(unit_cube_level().brushes);
        let opts = MapOptions::default();
        let quake = parse(&write_map(&lv, &opts));
        let valve_bytes = write_map_as(&lv, &opts, MapFormat::Valve220);
        let valve = parse(&valve_bytes);
        let world = valve.worldspawn().expect("worldspawn");
        assert_eq!(world.keys[1], ("mapversion".into(), "220".into()));
        assert_eq!(world.get("message"), quake.worldspawn().and_then(|w| w.get("message")));
        assert_eq!(valve.entities.len(), quake.entities.len());
        assert_eq!(valve.brush_count(), 702);
        assert_eq!(valve.side_count(), quake.side_count());
        let mut checked = 0;
        for (qb, vb) in quake.entities[0].brushes.iter().zip(&valve.entities[0].brushes) {
            assert_eq!(qb.sides.len(), vb.sides.len());
            for (q, v) in qb.sides.iter().zip(&vb.sides) {
                assert_eq!(q.points, v.points, "the same three points");
                assert_eq!(q.texture, v.texture);
                let (pq, pv) = (q.plane().expect("plane"), v.plane().expect("plane"));
                assert_eq!((pq.normal, pq.dist), (pv.normal, pv.dist));
                // ux uy uz uoff vx vy vz voff rot sx sy CONTENTS 0 0
                assert_eq!(v.numbers.len(), 14, "{:?}", v.numbers);
                let u = DVec3::new(v.numbers[0], v.numbers[1], v.numbers[2]);
                let w = DVec3::new(v.numbers[4], v.numbers[5], v.numbers[6]);
                // Four decimals: unit and perpendicular to within their rounding.
                assert!((u.length() - 1.0).abs() < 2e-4 && (w.length() - 1.0).abs() < 2e-4, "{u} {w}");
                assert!(u.dot(w).abs() < 2e-4, "{u} . {w}");
                assert!(
                    u.dot(pv.normal).abs() < 2e-4 && w.dot(pv.normal).abs() < 2e-4,
                    "{u} {w} {}",
                    pv.normal
                );
                assert_eq!(&v.numbers[8..11], &[0.0, VALVE_SCALE, VALVE_SCALE]);
                // The detail flag as in the Quake III text.
                assert_eq!(v.numbers[11], q.numbers[5]);
                checked += 1;
            }
        }
        assert_eq!(checked, 700 * 5 + 12);
        // A floor's axes are the Quake base axes themselves.
        assert_eq!(valve_axes(DVec3::Z), (DVec3::X, DVec3::NEG_Y));
        let (u, v) = valve_axes(DVec3::new(1.0, 0.0, 1.0).normalize());
        assert!((u - DVec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-12, "{u}");
        assert!((v - DVec3::NEG_Y).length() < 1e-12, "{v}");
        // Any thread count, the same bytes.
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        assert!(one.install(|| write_map_as(&lv, &opts, MapFormat::Valve220)) == valve_bytes);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_map(
            "{\n\"classname\" \"worldspawn\"\n{\n( 0 0 x ) ( 0 1 1 ) ( 1 0 1 ) t 0 0 0 0.5 0.5 0 0 0\n}\n}\n",
        )
        .expect_err("bad number");
        assert!(e.starts_with("line 4:"), "{e}");
        let e = parse_map("{\n\"classname\" \"worldspawn\"\n{\n").expect_err("eof");
        assert!(e.contains("end of file"), "{e}");
        let e = parse_map("{\n\"classname\"\n}\n").expect_err("no value");
        assert!(e.starts_with("line 2:"), "{e}");
        let e = parse_map("}\n").expect_err("stray");
        assert!(e.starts_with("line 1:"), "{e}");
    }

    /// Ad-hoc timing: `cargo test --release -p quarry-core --lib write::quake3 -- --ignored --nocapture`.
    #[test]
    #[ignore = "timing, run by hand in release"]
    fn timing_160k_brushes() {
        let lv = many_brushes(160_000);
        let opts = MapOptions::default();
        let _ = write_map(&lv, &opts);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let mut best = f64::INFINITY;
            let mut len = 0;
            for _ in 0..5 {
                let t = std::time::Instant::now();
                let out = pool.install(|| write_map(&lv, &opts));
                best = best.min(t.elapsed().as_secs_f64());
                len = out.len();
            }
            println!(
                "write_map: 160000 brushes, {len} bytes, {threads} thread(s): best of 5 {best:.3} s ({:.0} MB/s)",
                len as f64 / best / 1e6
            );
        }
    }
}
