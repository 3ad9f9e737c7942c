//! Engine profiles: what each map compiler and engine takes, and the check the
//! writer makes before it writes a level for one.
//!
//! Limits as read in each compiler's source (not copied: only the figures):
//!
//! | profile | source | brushes | planes | brush sides | sides a brush |
//! |---|---|---|---|---|---|
//! | `q3map`: id's q3map (Quake III Arena 1.32) | id-Software/Quake-III-Arena `common/qfiles.h` (`MAX_MAP_BRUSHES 0x8000`, `MAX_MAP_PLANES 0x20000`, `MAX_MAP_BRUSHSIDES 0x20000`), `q3map/map.c` (planes are stored in pairs: a plane and its opposite) | 32,768 | 131,072 | 131,072 | - |
//! | `q3map2-gtk`: GtkRadiant 1.5's q3map2 (2.5.16) | TTimo/GtkRadiant `tools/quake3/q3map2/q3map2.h` (`MAX_MAP_BRUSHES 0x10000`, `MAX_MAP_PLANES 0x100000`, `MAX_MAP_BRUSHSIDES 0x100000`, `MAX_BUILD_SIDES 300`) | 65,536 | 1,048,576 | 1,048,576 | 300 |
//! | `q3map2`: q3map2 2.5.17n (netradiant-custom) | Garux/netradiant-custom @ 10165e88 `tools/quake3/q3map2/q3map2.h`: brushes, planes and sides are growing vectors (no `MAX_MAP_BRUSHES` left); `MAX_BUILD_SIDES 1024`; `MAX_MAP_VISCLUSTERS 0x4000` | - | - | - | 1,024 |
//! | Torque map2dif (float) | `torque::rules`: fewer than 64 planes a brush, 32,767 planes a `.dif` | split into pieces | 32,767 a piece | - | 63 |
//! | early Torque (integer) | the same, whole-number coordinates within +-4096 a piece (thesis 4.6) | split into pieces | 32,767 a piece | - | 63 |
//!
//! Every Quake III profile has the +-65,536 world of q3map2 (`MAX_WORLD_COORD`); the
//! sanity check keeps every corner inside it. The Quake III engine draws at most 2,048
//! entities a frame, which the thesis (4.6) saw become an issue near 10,000 brushes
//! (missing or blinking geometry, renderer crashes): a level past
//! [`DRAWN_ENTITY_BRUSHES`] is written with a warning. The Torque writer splits a level
//! into pieces that each keep map2dif's limits (`torque::pieces`, [`torque::rules`](super::torque::rules));
//! a Quake III `.map` is one BSP, so past a limit it is refused with the figure.
//!
//! Counts: brushes as written; planes as q3map stores them, every distinct plane and
//! its opposite (distinct: normals within 1e-5, distances within 0.01, q3map's
//! `NORMAL_EPSILON` and `DIST_EPSILON`); brush sides as written plus the axial bevel
//! planes q3map adds to every brush that lacks them (`AddBrushBevels`; its edge
//! bevels come on top, so the figure is a lower bound).

use super::WriteError;
use super::torque::TorqueProfile;
use crate::geom::{DVec3, Plane, WORLD_HALF};
use crate::solid::Level;
use crate::survey::Warning;
use serde::{Deserialize, Serialize};

/// Brushes past which the thesis (4.6) saw Quake III reach its 2,048 drawn entities a frame.
pub const DRAWN_ENTITY_BRUSHES: usize = 10_000;

/// The Quake III engine's drawn entities a frame (thesis 4.6).
pub const DRAWN_ENTITIES: usize = 2_048;

/// The brush sides of a .bsp stock bspc (the bots' navigation, github TTimo/bspc) takes:
/// `l_bsp_q3.c` `Q3_FindVisibleBrushSides` marks them in a fixed array of
/// `Q3_MAX_MAP_BRUSHSIDES` and crashes past it, whatever entity holds the brushes
/// (pdal_4_6_crop's 13,191 brushes; the demo mine's 7,834 brushes, 131,601 sides in the
/// .bsp: docs/benchmarks.md).
pub const BSPC_BRUSH_SIDES: usize = 65_536;

/// Which Quake III map compiler the `.map` is written for (`engine`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Engine {
    /// id's q3map, as shipped with Quake III Arena (32,768 brushes, 131,072 planes).
    #[serde(rename = "q3map")]
    Q3map,
    /// GtkRadiant 1.5's q3map2 2.5.16 (65,536 brushes, 1,048,576 planes).
    #[serde(rename = "q3map2-gtk")]
    Q3map2Gtk,
    /// q3map2 2.5.17n of netradiant-custom: no fixed brush or plane limit.
    #[default]
    #[serde(rename = "q3map2")]
    Q3map2,
}

impl Engine {
    /// Every profile, oldest first.
    pub const ALL: [Engine; 3] = [Engine::Q3map, Engine::Q3map2Gtk, Engine::Q3map2];

    /// The option's value, as written (`q3map`, `q3map2-gtk`, `q3map2`).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Q3map => "q3map",
            Engine::Q3map2Gtk => "q3map2-gtk",
            Engine::Q3map2 => "q3map2",
        }
    }

    /// Its limits.
    pub fn limits(self) -> Limits {
        match self {
            Engine::Q3map => Limits {
                compiler: "id's q3map (Quake III Arena 1.32)",
                brushes: Some(32_768),
                planes: Some(131_072),
                brush_sides: Some(131_072),
                sides_per_brush: None,
                coordinate: WORLD_HALF,
                pieces: false,
            },
            Engine::Q3map2Gtk => Limits {
                compiler: "GtkRadiant 1.5's q3map2 2.5.16",
                brushes: Some(65_536),
                planes: Some(1_048_576),
                brush_sides: Some(1_048_576),
                sides_per_brush: Some(300),
                coordinate: WORLD_HALF,
                pieces: false,
            },
            Engine::Q3map2 => Limits {
                compiler: "q3map2 2.5.17n",
                brushes: None,
                planes: None,
                brush_sides: None,
                sides_per_brush: Some(1_024),
                coordinate: WORLD_HALF,
                pieces: false,
            },
        }
    }

    /// The first profile after this one that takes more (what to switch to).
    fn larger(self) -> Engine {
        match self {
            Engine::Q3map => Engine::Q3map2Gtk,
            Engine::Q3map2Gtk | Engine::Q3map2 => Engine::Q3map2,
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Engine {
    type Err = String;
    fn from_str(s: &str) -> Result<Engine, String> {
        Engine::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("'{s}': expected q3map, q3map2-gtk or q3map2"))
    }
}

/// What one compiler or engine takes (`None`: no fixed limit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// The compiler, in words.
    pub compiler: &'static str,
    /// Brushes a map (a piece, when `pieces`).
    pub brushes: Option<usize>,
    /// Planes a map (each plane and its opposite for q3map's family).
    pub planes: Option<usize>,
    /// Brush sides a map, bevels included.
    pub brush_sides: Option<usize>,
    /// Sides one brush may have.
    pub sides_per_brush: Option<usize>,
    /// Coordinates within +- this (map units, or file units of a Torque piece).
    pub coordinate: f64,
    /// The writer splits the level into pieces that each keep the limits.
    pub pieces: bool,
}

/// The limits of a Torque profile: map2dif's ([`TorqueProfile::limits`], from
/// [`torque::rules`](super::torque::rules)), kept a piece at a time.
pub fn torque_limits(profile: TorqueProfile) -> Limits {
    let t = profile.limits();
    Limits {
        compiler: match profile {
            TorqueProfile::Float => "Torque's map2dif (TGE 1.5)",
            TorqueProfile::Integer => "early Torque's map2dif (integer coordinates)",
        },
        brushes: None,
        planes: Some(t.max_planes),
        brush_sides: None,
        sides_per_brush: Some(t.max_brush_planes),
        coordinate: t.coordinate_limit,
        pieces: true,
    }
}

/// A level's counts as a compiler of q3map's family sees them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Brushes.
    pub brushes: usize,
    /// Planes, each distinct plane and its opposite.
    pub planes: usize,
    /// Brush sides with the axial bevels (a lower bound of q3map's).
    pub brush_sides: usize,
    /// The most sides of one brush, and that brush's index.
    pub most_sides: (usize, usize),
}

/// Count what `limits` bounds (planes only when it bounds them: they cost a sort).
pub fn count(level: &Level, limits: &Limits) -> Counts {
    let mut c = Counts { brushes: level.brushes.len(), ..Counts::default() };
    let mut keys = Vec::new();
    let want_planes = limits.planes.is_some();
    for (i, b) in level.brushes.iter().enumerate() {
        let mut axial = [false; 6];
        for s in &b.sides {
            let Some(p) = Plane::from_map_points(&s.points) else { continue };
            for (a, seen) in axial.iter_mut().enumerate() {
                let (axis, sign) = (a / 2, if a % 2 == 0 { 1.0 } else { -1.0 });
                if (p.normal[axis] - sign).abs() < NORMAL_EPSILON {
                    *seen = true;
                }
            }
            if want_planes {
                keys.push(plane_key(&p));
            }
        }
        c.brush_sides += b.sides.len() + axial.iter().filter(|s| !**s).count();
        if b.sides.len() > c.most_sides.0 {
            c.most_sides = (b.sides.len(), i);
        }
    }
    if want_planes {
        keys.sort_unstable();
        keys.dedup();
        c.planes = 2 * keys.len();
    }
    c
}

/// q3map's `NORMAL_EPSILON`: normals closer than this on every axis are one.
const NORMAL_EPSILON: f64 = 1e-5;
/// q3map's `DIST_EPSILON`: distances closer than this are one.
const DIST_EPSILON: f64 = 0.01;

/// A plane up to its sign, on q3map's grid of equal planes.
fn plane_key(p: &Plane) -> [i64; 4] {
    let (mut n, mut d) = (p.normal, p.dist);
    let first = if n.x.abs() > NORMAL_EPSILON {
        n.x
    } else if n.y.abs() > NORMAL_EPSILON {
        n.y
    } else {
        n.z
    };
    if first < 0.0 {
        n = -n;
        d = -d;
    }
    let q = |x: f64, step: f64| (x / step).round() as i64;
    [q(n.x, NORMAL_EPSILON), q(n.y, NORMAL_EPSILON), q(n.z, NORMAL_EPSILON), q(d, DIST_EPSILON)]
}

/// A count in words with thousands separators: `41,230`.
pub fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The brush sides bspc marks in the level's .bsp ([`BSPC_BRUSH_SIDES`] takes): the
/// brushes as written with q3map2's axial bevels ([`Counts::brush_sides`]) and its edge
/// bevels ([`edge_bevels`]), and the six of each of the bots' axial boxes.
pub fn bspc_sides(level: &Level) -> usize {
    // Planes are not needed: their count costs a sort.
    let limits = Limits { planes: None, ..Engine::Q3map2.limits() };
    bspc_sides_counted(level, &count(level, &limits))
}

/// [`bspc_sides`] of `level` whose counts are `c`.
fn bspc_sides_counted(level: &Level, c: &Counts) -> usize {
    // The bots' boxes are axial: six sides each, no bevels.
    c.brush_sides + level.brushes.iter().map(edge_bevels).sum::<usize>() + 6 * level.bot_clip.len()
}

/// The edge bevels q3map2 adds to `brush` (`AddBrushBevels`): for every edge of a
/// face that is not axial, the planes through it whose normal is the edge crossed
/// with an axis, when every corner of the brush lies behind them (within 0.1) and no
/// side or earlier bevel has that plane.
pub fn edge_bevels(brush: &crate::solid::Brush) -> usize {
    let faces = crate::solid::brush_faces(brush);
    let corners: Vec<DVec3> = faces.iter().flat_map(|(_, c)| c.iter().copied()).collect();
    let mut planes: Vec<(DVec3, f64)> = brush
        .sides
        .iter()
        .filter_map(|s| Plane::from_map_points(&s.points))
        .map(|p| (p.normal, p.dist))
        .collect();
    let axial = |v: DVec3| (0..3).any(|k| (v[k].abs() - 1.0).abs() < NORMAL_EPSILON);
    let same = |(n, d): (DVec3, f64), (m, e): (DVec3, f64)| {
        (n - m).abs().max_element() < NORMAL_EPSILON && (d - e).abs() < DIST_EPSILON
    };
    let mut bevels = 0;
    for (_, w) in &faces {
        for j in 0..w.len() {
            let edge = w[j] - w[(j + 1) % w.len()];
            if edge.length() < 0.5 || axial(edge.normalize()) {
                continue;
            }
            let edge = edge.normalize();
            for axis in 0..3 {
                for dir in [-1.0, 1.0] {
                    let mut a = DVec3::ZERO;
                    a[axis] = dir;
                    let n = edge.cross(a);
                    if n.length() < 0.5 {
                        continue;
                    }
                    let n = n.normalize();
                    let plane = (n, w[j].dot(n));
                    if planes.iter().any(|&p| same(p, plane))
                        || corners.iter().any(|c| c.dot(n) - plane.1 > 0.1)
                    {
                        continue;
                    }
                    planes.push(plane);
                    bevels += 1;
                }
            }
        }
    }
    bevels
}

/// Whether `level` can be compiled by `engine`'s compiler: its counts, or the first
/// limit it passes. A level past [`DRAWN_ENTITY_BRUSHES`] gets a warning.
///
/// # Errors
/// [`WriteError::OverLimit`] naming the count, the limit, the excess, and the profile
/// that takes more.
pub fn check(level: &Level, engine: Engine) -> Result<(Counts, Vec<Warning>), WriteError> {
    let limits = engine.limits();
    let c = count(level, &limits);
    let over = |what: &'static str, count: usize, limit: Option<usize>| match limit {
        Some(limit) if count > limit => Some(WriteError::OverLimit {
            what,
            count,
            limit,
            engine,
            compiler: limits.compiler,
            larger: engine.larger(),
        }),
        _ => None,
    };
    if let Some(e) = over("brushes", c.brushes, limits.brushes)
        .or_else(|| over("planes", c.planes, limits.planes))
        .or_else(|| over("brush sides", c.brush_sides, limits.brush_sides))
    {
        return Err(e);
    }
    if let Some(max) = limits.sides_per_brush
        && c.most_sides.0 > max
    {
        return Err(WriteError::BrushSides {
            brush: c.most_sides.1,
            sides: c.most_sides.0,
            max,
            compiler: limits.compiler,
        });
    }
    let mut warnings = Vec::new();
    if c.brushes > DRAWN_ENTITY_BRUSHES {
        warnings.push(Warning::new(
            "engine",
            format!(
                "{} brushes: the Quake III engine draws at most {} entities a frame, which the thesis (4.6) saw \
                 reached near {} brushes (missing or blinking geometry); a coarser surface or hint brushes help",
                thousands(c.brushes),
                thousands(DRAWN_ENTITIES),
                thousands(DRAWN_ENTITY_BRUSHES)
            ),
        ));
    }
    let sides = bspc_sides_counted(level, &c);
    if sides > BSPC_BRUSH_SIDES {
        let per = (sides - 6 * level.bot_clip.len()) as f64 / c.brushes.max(1) as f64;
        let fit =
            ((BSPC_BRUSH_SIDES - (6 * level.bot_clip.len()).min(BSPC_BRUSH_SIDES)) as f64 / per) as usize;
        warnings.push(Warning::new(
            "engine",
            format!(
                "about {} brush sides (the brushes as written and q3map2's axial and edge bevels): \
                 bspc, which builds the bots' navigation, crashes past {} (Q3_FindVisibleBrushSides), so the level \
                 gets no bots; write at most about {} surface brushes (a larger --tolerance simplifies the surface \
                 further)",
                thousands(sides),
                thousands(BSPC_BRUSH_SIDES),
                thousands(fit)
            ),
        ));
    }
    Ok((c, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write::quake3::tests::many_brushes;

    #[test]
    fn thousands_are_grouped() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(41_230), "41,230");
        assert_eq!(thousands(1_048_576), "1,048,576");
    }

    #[test]
    fn limits_as_read_in_the_compilers() {
        let q = Engine::Q3map.limits();
        assert_eq!((q.brushes, q.planes, q.brush_sides), (Some(32_768), Some(131_072), Some(131_072)));
        let g = Engine::Q3map2Gtk.limits();
        assert_eq!((g.brushes, g.planes, g.sides_per_brush), (Some(65_536), Some(1_048_576), Some(300)));
        let n = Engine::Q3map2.limits();
        assert_eq!((n.brushes, n.planes, n.sides_per_brush), (None, None, Some(1_024)));
        let t = torque_limits(TorqueProfile::Float);
        assert_eq!((t.planes, t.sides_per_brush, t.pieces), (Some(32_767), Some(63), true));
        assert_eq!(torque_limits(TorqueProfile::Integer).coordinate, 4096.0);
        assert_eq!(Engine::default(), Engine::Q3map2);
        for e in Engine::ALL {
            assert_eq!(e.name().parse::<Engine>(), Ok(e));
        }
    }

    /// Five-sided prisms: 5 sides and the axial bevels each lacks; the planes of the
    /// many-brush level's prisms are mostly distinct.
    #[test]
    fn counts_as_q3map_sees_them() {
        let level = many_brushes(1_000);
        let c = count(&level, &Engine::Q3map.limits());
        assert_eq!(c.brushes, 1_000);
        // Two walls of each prism are axial (along x and along y); q3map adds the other
        // four axial bevels.
        assert_eq!(c.brush_sides, 1_000 * (5 + 4));
        assert_eq!(c.most_sides, (5, 0));
        // The walls of a row of prisms along x (y constant) are one plane: 2,758
        // distinct planes, each stored with its opposite.
        assert_eq!(c.planes, 5_516);
        // The bottoms of prisms at one height are one plane.
        let mut flat = many_brushes(400);
        for b in &mut flat.brushes {
            for p in &mut b.sides[1].points {
                p.z = -100.0;
            }
        }
        let c1 = count(&flat, &Engine::Q3map.limits());
        let c0 = count(&many_brushes(400), &Engine::Q3map.limits());
        assert!(c1.planes < c0.planes, "{} vs {}", c1.planes, c0.planes);
    }

    /// Prisms of 5 sides, 4 axial bevels and the 4 edge bevels q3map2 adds to their
    /// sloping walls: 13 sides each; 5,042 of them are 65,546 sides, past bspc's
    /// 65,536 by the figure, with the brushes that would fit (65,536 / 13).
    #[test]
    fn past_bspc_s_brush_sides_the_bots_get_a_warning() {
        let one = many_brushes(1);
        assert_eq!((edge_bevels(&one.brushes[0]), bspc_sides(&one)), (4, 13));
        let (c, w) = check(&many_brushes(5_042), Engine::Q3map2).unwrap();
        assert_eq!(c.brush_sides, 5_042 * 9);
        let bspc: Vec<_> = w.iter().filter(|w| w.message.contains("bspc")).collect();
        assert_eq!(bspc.len(), 1);
        assert!(bspc[0].message.starts_with("about 65,546 brush sides"), "{}", bspc[0].message);
        assert!(bspc[0].message.contains("at most about 5,041 surface brushes"), "{}", bspc[0].message);
        let (_, w) = check(&many_brushes(5_041), Engine::Q3map2).unwrap();
        assert!(w.iter().all(|w| !w.message.contains("bspc")));
    }

    #[test]
    fn over_the_limit_by_the_figure() {
        let level = many_brushes(33_000);
        let e = check(&level, Engine::Q3map).expect_err("over q3map's brush sides");
        // 33,000 prisms have 297,000 sides with bevels, past the 131,072 too, but the
        // brush count is checked first.
        assert_eq!(
            e.to_string(),
            "33,000 brushes, over the limit of 32,768 of id's q3map (Quake III Arena 1.32) by 232"
        );
        let (c, w) = check(&level, Engine::Q3map2).expect("q3map2 takes any number");
        assert_eq!(c.brushes, 33_000);
        // And bspc's 65,536 brush sides.
        assert_eq!(w.len(), 2);
        assert!(
            w[0].message.starts_with("33,000 brushes: the Quake III engine draws at most 2,048"),
            "{}",
            w[0]
        );
        let small = many_brushes(20_000);
        let e = check(&small, Engine::Q3map).expect_err("over q3map's brush sides");
        assert_eq!(
            e.to_string(),
            "180,000 brush sides, over the limit of 131,072 of id's q3map (Quake III Arena 1.32) by 48,928"
        );
        assert!(check(&small, Engine::Q3map2Gtk).is_ok());
        // Under the drawn entities' 10,000 brushes; only bspc's brush sides (117,000) warn.
        let (_, w) = check(&many_brushes(9_000), Engine::Q3map2).expect("fits");
        assert_eq!(w.len(), 1);
        assert!(w[0].message.starts_with("about 117,000 brush sides"), "{}", w[0]);
    }
}
