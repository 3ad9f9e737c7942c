//! What a bot can reach from the player start in an [`Aas`]: the area it lands in, the
//! areas reachable from there over the reachability graph with the travel types Quake
//! III's bots use by default (`TFL_DEFAULT`), their share of the grounded areas by
//! count and by floor area, the farthest one, and the grounded areas left out, joined
//! into islands by the faces they share.

use super::{AREA_DISABLED, AREACONTENTS_AVOIDED, Aas};
use crate::geom::{Aabb, DVec3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// `TRAVEL_*` types in botlib's `TFL_DEFAULT`: walk, crouch, barrier jump, jump,
/// ladder, walk off a ledge, swim, water jump, teleport, elevator, jump pad, func_bobbing.
/// Not rocket, BFG, grapple, double, ramp or strafe jumps, which a bot only uses when
/// told to.
pub const DEFAULT_TRAVEL: [i32; 12] = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 18, 19];

/// How far below the player start the landing area is looked for (map units), and the step.
const DROP: f64 = 8192.0;
const DROP_STEP: f64 = 4.0;

/// Grounded areas the start does not reach, joined by their shared faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Island {
    /// Its areas.
    pub areas: usize,
    /// Their floor's plan area (square map units).
    pub floor: f64,
    /// Their bounding box.
    pub bounds: Aabb,
}

/// A route found to an area.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// The area.
    pub area: u32,
    /// Its length along the reachabilities' start and end points (map units).
    pub length: f64,
    /// Reachabilities taken.
    pub hops: usize,
    /// Their travel time (bspc's, hundredths of a second; not the walk inside areas).
    pub time: u32,
}

/// The figures of [`analyse`].
#[derive(Clone, Debug, PartialEq)]
pub struct Reached {
    /// The player start given.
    pub start: DVec3,
    /// The grounded area the bot lands in from it.
    pub start_area: u32,
    /// How far it falls to get there (0 when the start is in it).
    pub drop: f64,
    /// Areas in the file (without the dummy area 0).
    pub areas: usize,
    /// Grounded ones (`AREA_GROUNDED`).
    pub grounded: usize,
    /// Grounded ones reached.
    pub grounded_reached: usize,
    /// Every area reached (grounded or not).
    pub reached: usize,
    /// Plan area of all ground faces (square map units).
    pub floor: f64,
    /// Of the reached areas' ground faces.
    pub floor_reached: f64,
    /// Grounded areas reached only with a travel type outside [`DEFAULT_TRAVEL`].
    pub special_only: usize,
    /// The reached area farthest in a straight line from the start, its centre's distance
    /// and its route.
    pub farthest: Option<(f64, Route)>,
    /// The unreached grounded areas as islands, largest floor first.
    pub islands: Vec<Island>,
    /// Each area's route from the start (`None`: unreached).
    routes: Vec<Option<Route>>,
}

impl Reached {
    /// Fraction of the grounded areas reached, by count.
    pub fn count_fraction(&self) -> f64 {
        if self.grounded == 0 { 0.0 } else { self.grounded_reached as f64 / self.grounded as f64 }
    }

    /// Fraction of the floor reached, by plan area.
    pub fn floor_fraction(&self) -> f64 {
        if self.floor <= 0.0 { 0.0 } else { self.floor_reached / self.floor }
    }

    /// The route to area `a`, if it is reached.
    pub fn route(&self, a: u32) -> Option<&Route> {
        self.routes.get(a as usize)?.as_ref()
    }

    /// The route to the grounded area a bot lands in from `goal` (the point dropped as
    /// the start is), if the start reaches it.
    pub fn route_to(&self, aas: &Aas, goal: DVec3) -> Option<&Route> {
        let (area, _) = landing(aas, goal)?;
        self.route(area)
    }
}

/// Why the analysis cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// No grounded area under the start.
    #[error(
        "no grounded bot area at or under the player start ({x:.1} {y:.1} {z:.1}) within {DROP} units: \
         bspc built no floor there (the start is in solid or over a void)"
    )]
    NoFloor {
        /// The start.
        x: f64,
        /// The start.
        y: f64,
        /// The start.
        z: f64,
    },
}

/// The grounded area a bot falls into from `p`, and how far it falls.
fn landing(aas: &Aas, p: DVec3) -> Option<(u32, f64)> {
    let steps = (DROP / DROP_STEP) as usize;
    (0..=steps).find_map(|k| {
        let d = k as f64 * DROP_STEP;
        let a = aas.point_area(p - DVec3::Z * d)?;
        aas.grounded(a as usize).then_some((a, d))
    })
}

/// Whether a bot routes into area `a` at all (not disabled, no lava, slime or do-not-enter).
fn enterable(aas: &Aas, a: usize) -> bool {
    let s = aas.settings[a];
    s.flags & AREA_DISABLED == 0 && s.contents & AREACONTENTS_AVOIDED == 0
}

/// Shortest routes (by length along the reachabilities) from area `from`, over the travel
/// types `allowed` accepts.
fn routes(aas: &Aas, from: u32, at: DVec3, allowed: impl Fn(i32) -> bool) -> Vec<Option<Route>> {
    let n = aas.areas.len();
    let mut best: Vec<Option<Route>> = vec![None; n];
    let mut pos = vec![at; n];
    best[from as usize] = Some(Route { area: from, length: 0.0, hops: 0, time: 0 });
    // lengths are non-negative, so their bits order as they do; ties by area number
    let mut heap = BinaryHeap::from([Reverse((0u64, from))]);
    while let Some(Reverse((bits, a))) = heap.pop() {
        let Some(here) = best[a as usize].clone() else { continue };
        if here.length.to_bits() != bits {
            continue;
        }
        for r in aas.reach_from(a as usize) {
            let t = r.area as usize;
            if t == 0 || !allowed(r.travel & 0x00ff_ffff) || !enterable(aas, t) {
                continue;
            }
            let length = here.length + pos[a as usize].distance(r.start) + r.start.distance(r.end);
            if best[t].as_ref().is_none_or(|b| length < b.length) {
                let time = here.time + u32::from(r.time);
                best[t] = Some(Route { area: t as u32, length, hops: here.hops + 1, time });
                pos[t] = r.end;
                heap.push(Reverse((length.to_bits(), t as u32)));
            }
        }
    }
    best
}

/// The figures of what a bot reaches from `start` (the level's player start).
pub fn analyse(aas: &Aas, start: DVec3) -> Result<Reached, ReachError> {
    let (start_area, drop) =
        landing(aas, start).ok_or(ReachError::NoFloor { x: start.x, y: start.y, z: start.z })?;
    let at = start - DVec3::Z * drop;
    let routes_default = routes(aas, start_area, at, |t| DEFAULT_TRAVEL.contains(&t));
    let routes_any = routes(aas, start_area, at, |t| t != 1);
    let n = aas.areas.len();
    let floors: Vec<f64> = (0..n).map(|a| if aas.grounded(a) { aas.floor_area(a) } else { 0.0 }).collect();
    let grounded: Vec<usize> = (1..n).filter(|&a| aas.grounded(a)).collect();
    let is_reached = |a: usize| routes_default[a].is_some();
    let farthest = (1..n)
        .filter_map(|a| Some((aas.areas[a].center.distance(at), routes_default[a].clone()?)))
        .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.area.cmp(&x.1.area)));
    let reached = Reached {
        start,
        start_area,
        drop,
        areas: n.saturating_sub(1),
        grounded: grounded.len(),
        grounded_reached: grounded.iter().filter(|&&a| is_reached(a)).count(),
        reached: (1..n).filter(|&a| is_reached(a)).count(),
        floor: grounded.iter().map(|&a| floors[a]).sum(),
        floor_reached: grounded.iter().filter(|&&a| is_reached(a)).map(|&a| floors[a]).sum(),
        special_only: grounded.iter().filter(|&&a| !is_reached(a) && routes_any[a].is_some()).count(),
        farthest,
        islands: islands(aas, &|a| aas.grounded(a) && !is_reached(a), &floors),
        routes: routes_default,
    };
    Ok(reached)
}

/// The areas `member` accepts, joined where two share a face, as islands, largest floor first.
fn islands(aas: &Aas, member: &dyn Fn(usize) -> bool, floors: &[f64]) -> Vec<Island> {
    let n = aas.areas.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for f in &aas.faces {
        let (a, b) = (f.front as usize, f.back as usize);
        if a > 0 && b > 0 && member(a) && member(b) {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut by_root: Vec<Option<Island>> = vec![None; n];
    for a in (1..n).filter(|&a| member(a)) {
        let r = root(&mut parent, a);
        let bounds = aas.areas[a].bounds;
        let island = by_root[r].get_or_insert(Island { areas: 0, floor: 0.0, bounds: Aabb::EMPTY });
        island.areas += 1;
        island.floor += floors[a];
        island.bounds =
            Aabb { min: island.bounds.min.min(bounds.min), max: island.bounds.max.max(bounds.max) };
    }
    let mut out: Vec<Island> = by_root.into_iter().flatten().collect();
    out.sort_by(|a, b| b.floor.total_cmp(&a.floor).then(a.bounds.min.x.total_cmp(&b.bounds.min.x)));
    out
}

/// The player start of a compiled level (`IBSP`): the origin of the first
/// `info_player_start` (or `info_player_deathmatch`) in its entity lump.
pub fn bsp_player_start(bsp: &[u8]) -> Option<DVec3> {
    if bsp.len() < 16 || &bsp[..4] != b"IBSP" {
        return None;
    }
    let word = |at: usize| i32::from_le_bytes([bsp[at], bsp[at + 1], bsp[at + 2], bsp[at + 3]]);
    let (offset, len) = (usize::try_from(word(8)).ok()?, usize::try_from(word(12)).ok()?);
    let text = bsp.get(offset..offset.checked_add(len)?)?;
    let text = String::from_utf8_lossy(text);
    text.split('{').find_map(|block| {
        let quoted: Vec<&str> = block.split('"').skip(1).step_by(2).collect();
        let value = |key: &str| quoted.as_chunks::<2>().0.iter().find(|[k, _]| *k == key).map(|[_, v]| *v);
        let class = value("classname")?;
        if class != "info_player_start" && class != "info_player_deathmatch" {
            return None;
        }
        let v: Vec<f64> = value("origin")?.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        (v.len() == 3).then(|| DVec3::new(v[0], v[1], v[2]))
    })
}

impl Reached {
    /// The figures as text, a line each; at most `islands` islands listed.
    pub fn lines(&self, islands: usize) -> Vec<String> {
        let s = self.start;
        let mut out = vec![
            format!(
                "Player start ({:.0} {:.0} {:.0}): bot area {}{}",
                s.x,
                s.y,
                s.z,
                self.start_area,
                if self.drop > 0.0 { format!(", {:.0} units below", self.drop) } else { String::new() }
            ),
            format!(
                "Reached {} of {} grounded areas ({:.1}%), {:.0} of {:.0} square units of floor ({:.1}%); {} of {} areas in all",
                self.grounded_reached,
                self.grounded,
                100.0 * self.count_fraction(),
                self.floor_reached,
                self.floor,
                100.0 * self.floor_fraction(),
                self.reached,
                self.areas
            ),
        ];
        if let Some((d, r)) = &self.farthest {
            out.push(format!(
                "Farthest reached: area {}, {:.0} units from the start in a straight line, a route of {:.0} units ({} moves, travel time {:.1} s)",
                r.area,
                d,
                r.length,
                r.hops,
                f64::from(r.time) / 100.0
            ));
        }
        if self.special_only > 0 {
            out.push(format!(
                "{} grounded areas only with rocket, strafe or other special jumps",
                self.special_only
            ));
        }
        if !self.islands.is_empty() {
            out.push(format!(
                "Unreached: {} islands of grounded areas (joined by shared faces)",
                self.islands.len()
            ));
        }
        for i in self.islands.iter().take(islands) {
            let (a, b) = (i.bounds.min, i.bounds.max);
            out.push(format!(
                "  {} areas, {:.0} square units of floor, box ({:.0} {:.0} {:.0}) to ({:.0} {:.0} {:.0})",
                i.areas, i.floor, a.x, a.y, a.z, b.x, b.y, b.z
            ));
        }
        if self.islands.len() > islands {
            out.push(format!("  and {} more", self.islands.len() - islands));
        }
        out
    }
}
