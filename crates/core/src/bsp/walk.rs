//! A Quake III player walking the level's brushes: the page's walkthrough.
//!
//! The movement is Quake III's `bg_pmove.c` (GPL game code, read for its rules and
//! written anew here): a box of [`MINS`]..[`MAXS`] round the origin (56 units tall, the
//! eye [`VIEW_HEIGHT`] above the origin), ground friction and acceleration to
//! [`SPEED`], air control, gravity, jumping, sliding along up to four planes a move,
//! and stepping up ledges of at most [`STEP`] units. Collision is [`BrushTree::trace`]
//! against the brushes the level writes, so the player meets what the engine's player
//! would. Time advances in fixed ticks of [`TICK`] seconds (Quake III's `pmove_msec` 8),
//! so the same inputs give the same path whatever the frame rate.

use super::BrushTree;
use crate::geom::DVec3;

/// The player's box below and behind the origin (Quake III's `playerMins`).
pub const MINS: DVec3 = DVec3::new(-15.0, -15.0, -24.0);
/// The player's box above and ahead of the origin (`playerMaxs`): 56 units tall.
pub const MAXS: DVec3 = DVec3::new(15.0, 15.0, 32.0);
/// Eye height above the origin (`DEFAULT_VIEWHEIGHT`).
pub const VIEW_HEIGHT: f64 = 26.0;
/// The highest ledge walked up without jumping (`STEPSIZE`).
pub const STEP: f64 = 18.0;
/// Units per second squared (`g_gravity`).
pub const GRAVITY: f64 = 800.0;
/// Running speed, units per second (`g_speed`).
pub const SPEED: f64 = 320.0;
/// Upward speed of a jump (`JUMP_VELOCITY`).
pub const JUMP: f64 = 270.0;
/// Ground acceleration (`pm_accelerate`).
pub const ACCELERATE: f64 = 10.0;
/// Air acceleration (`pm_airaccelerate`).
pub const AIR_ACCELERATE: f64 = 1.0;
/// Ground friction (`pm_friction`).
pub const FRICTION: f64 = 6.0;
/// Below this speed friction stops the player as if at this speed (`pm_stopspeed`).
pub const STOP_SPEED: f64 = 100.0;
/// The least upward normal a floor has; steeper faces are slid down (`MIN_WALK_NORMAL`).
pub const MIN_WALK_NORMAL: f64 = 0.7;
/// Seconds a tick (125 a second).
pub const TICK: f64 = 0.008;
/// At most this many ticks a call of [`Walker::advance`] (a stalled page catches up
/// 0.2 s, not minutes).
pub const MAX_TICKS: u32 = 25;

/// Velocity clipped off a plane is pushed this much further away (`OVERCLIP`).
const OVERCLIP: f64 = 1.001;
/// A move stops this far short of the face it meets, so the next starts outside it.
const BACK_OFF: f64 = 0.03125;
/// Planes a slide move remembers (`MAX_CLIP_PLANES`).
const MAX_PLANES: usize = 5;

/// What the player wants this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Intent {
    /// Forward (+) or back (-), -1..1.
    pub forward: f64,
    /// Right (+) or left (-), -1..1.
    pub right: f64,
    /// Jump held.
    pub jump: bool,
    /// Direction faced, radians around z (0 = +x, counter-clockwise).
    pub yaw: f64,
}

/// The player: where it is and how it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Player {
    /// The origin (the box is `origin + MINS .. origin + MAXS`), map units.
    pub origin: DVec3,
    /// Units per second.
    pub velocity: DVec3,
    /// The normal of the floor stood on (walkable or not), `None` in the air.
    pub ground: Option<DVec3>,
    /// The box overlaps a brush (spawned or pushed into one) and no nudge freed it.
    pub stuck: bool,
    jump_held: bool,
}

/// A box trace of the player's size.
struct Trace {
    fraction: f64,
    end: DVec3,
    normal: DVec3,
    /// It started inside a brush.
    solid: bool,
}

fn trace(tree: &BrushTree, from: DVec3, to: DVec3) -> Trace {
    let half = (MAXS - MINS) * 0.5;
    let centre = (MAXS + MINS) * 0.5;
    match tree.trace(from + centre, to + centre, half) {
        None => Trace { fraction: 1.0, end: to, normal: DVec3::ZERO, solid: false },
        Some(h) if h.normal == DVec3::ZERO => {
            Trace { fraction: 0.0, end: from, normal: DVec3::ZERO, solid: true }
        }
        Some(h) => {
            let length = (to - from).length();
            let fraction =
                if length > 0.0 { ((h.fraction * length - BACK_OFF) / length).max(0.0) } else { 0.0 };
            Trace { fraction, end: from + (to - from) * fraction, normal: h.normal, solid: false }
        }
    }
}

/// `v` with its part into `normal` taken off (and a little more).
fn clip(v: DVec3, normal: DVec3) -> DVec3 {
    let back = v.dot(normal);
    let back = if back < 0.0 { back * OVERCLIP } else { back / OVERCLIP };
    v - normal * back
}

impl Player {
    /// A player at `start` (an `info_player_start` origin, map units), lifted out of any
    /// brush it overlaps by up to a step and a half, not moving.
    pub fn spawn(tree: &BrushTree, start: DVec3) -> Player {
        let mut p =
            Player { origin: start, velocity: DVec3::ZERO, ground: None, stuck: false, jump_held: false };
        p.unstick(tree);
        p
    }

    /// The eye, map units.
    pub fn eye(&self) -> DVec3 {
        self.origin + DVec3::new(0.0, 0.0, VIEW_HEIGHT)
    }

    /// Whether the box is free of every brush (it may rest on them).
    pub fn is_clear(&self, tree: &BrushTree) -> bool {
        let b = crate::geom::Aabb { min: self.origin + MINS, max: self.origin + MAXS };
        tree.box_is_clear(&b)
    }

    /// Move out of a brush the box overlaps: straight up first (as a spawn point sunk
    /// into a floor), then a unit to the sides (Quake III's `PM_CorrectAllSolid`).
    fn unstick(&mut self, tree: &BrushTree) {
        if self.is_clear(tree) {
            self.stuck = false;
            return;
        }
        let up = (1..=(STEP * 1.5) as i32).map(|k| DVec3::new(0.0, 0.0, f64::from(k)));
        let sides = (0..27).map(|i| {
            DVec3::new([-1.0, 0.0, 1.0][i % 3], [-1.0, 0.0, 1.0][i / 3 % 3], [0.0, 1.0, -1.0][i / 9])
        });
        let tries = up.chain(sides);
        let here = self.origin;
        for d in tries {
            self.origin = here + d;
            if self.is_clear(tree) {
                self.stuck = false;
                return;
            }
        }
        self.origin = here;
        self.stuck = true;
    }

    /// One tick of `dt` seconds with `intent` (Quake III's `PmoveSingle` for a
    /// walking player).
    pub fn tick(&mut self, tree: &BrushTree, intent: &Intent, dt: f64) {
        if self.stuck {
            self.unstick(tree);
        }
        self.ground_trace(tree);
        let walking = self.ground.is_some_and(|n| n.z >= MIN_WALK_NORMAL);
        if walking && intent.jump && !self.jump_held {
            self.ground = None;
            self.velocity.z = JUMP;
            self.jump_held = true;
            self.air_move(tree, intent, dt);
        } else if walking {
            self.walk_move(tree, intent, dt);
        } else {
            self.air_move(tree, intent, dt);
        }
        if !intent.jump {
            self.jump_held = false;
        }
        self.ground_trace(tree);
    }

    /// The floor under the box (a quarter unit down), if any; a jump leaves it.
    fn ground_trace(&mut self, tree: &BrushTree) {
        let t = trace(tree, self.origin, self.origin - DVec3::new(0.0, 0.0, 0.25));
        if t.solid {
            self.unstick(tree);
            self.ground = None;
            return;
        }
        if t.fraction >= 1.0 || (self.velocity.z > 0.0 && self.velocity.dot(t.normal) > 10.0) {
            self.ground = None;
            return;
        }
        self.ground = Some(t.normal);
        if t.normal.z >= MIN_WALK_NORMAL {
            // Stand on the floor (Quake III hovers up to the quarter unit above it).
            self.origin = t.end;
            if self.velocity.z < 0.0 {
                self.velocity.z = 0.0; // landed
            }
        }
    }

    /// The wanted direction and speed from `intent`, level (or along `floor`).
    fn wish(intent: &Intent, floor: Option<DVec3>) -> (DVec3, f64) {
        let (s, c) = intent.yaw.sin_cos();
        let mut forward = DVec3::new(c, s, 0.0);
        let mut right = DVec3::new(s, -c, 0.0);
        if let Some(n) = floor {
            forward = clip(forward, n).normalize_or_zero();
            right = clip(right, n).normalize_or_zero();
        }
        let (f, r) = (intent.forward.clamp(-1.0, 1.0), intent.right.clamp(-1.0, 1.0));
        let wish = forward * f + right * r;
        let amount = (f * f + r * r).sqrt().min(1.0);
        (wish.normalize_or_zero(), SPEED * amount)
    }

    fn accelerate(&mut self, dir: DVec3, speed: f64, accel: f64, dt: f64) {
        let add = speed - self.velocity.dot(dir);
        if add <= 0.0 {
            return;
        }
        self.velocity += dir * (accel * dt * speed).min(add);
    }

    fn friction(&mut self, dt: f64) {
        let flat = DVec3::new(self.velocity.x, self.velocity.y, 0.0);
        let speed = flat.length();
        if speed < 1.0 {
            self.velocity.x = 0.0;
            self.velocity.y = 0.0;
            return;
        }
        let drop = speed.max(STOP_SPEED) * FRICTION * dt;
        self.velocity *= (speed - drop).max(0.0) / speed;
    }

    fn walk_move(&mut self, tree: &BrushTree, intent: &Intent, dt: f64) {
        let floor = self.ground.unwrap_or(DVec3::Z);
        self.friction(dt);
        let (dir, speed) = Self::wish(intent, Some(floor));
        self.accelerate(dir, speed, ACCELERATE, dt);
        // Slide along the floor without losing speed on slopes.
        let v = self.velocity.length();
        self.velocity = clip(self.velocity, floor).normalize_or_zero() * v;
        if self.velocity.x == 0.0 && self.velocity.y == 0.0 {
            return;
        }
        self.step_slide(tree, false, dt);
    }

    fn air_move(&mut self, tree: &BrushTree, intent: &Intent, dt: f64) {
        let (dir, speed) = Self::wish(intent, None);
        self.accelerate(dir, speed, AIR_ACCELERATE, dt);
        if let Some(n) = self.ground {
            self.velocity = clip(self.velocity, n); // a slope too steep to stand on
        }
        self.step_slide(tree, true, dt);
    }

    /// Quake III's `PM_StepSlideMove`: slide; if blocked, try again a step higher and
    /// come back down.
    fn step_slide(&mut self, tree: &BrushTree, gravity: bool, dt: f64) {
        let (start_o, start_v) = (self.origin, self.velocity);
        if !self.slide(tree, gravity, dt) {
            return; // got all the way
        }
        let down = trace(tree, start_o, start_o - DVec3::new(0.0, 0.0, STEP));
        // Never step up while still moving up (a jump), unless over a floor.
        if self.velocity.z > 0.0 && (down.fraction >= 1.0 || down.normal.z < MIN_WALK_NORMAL) {
            return;
        }
        let up = trace(tree, start_o, start_o + DVec3::new(0.0, 0.0, STEP));
        if up.solid {
            return;
        }
        let lifted = up.end.z - start_o.z;
        self.origin = up.end;
        self.velocity = start_v;
        self.slide(tree, gravity, dt);
        let fall = trace(tree, self.origin, self.origin - DVec3::new(0.0, 0.0, lifted));
        if !fall.solid {
            self.origin = fall.end;
        }
        if fall.fraction < 1.0 {
            self.velocity = clip(self.velocity, fall.normal);
        }
    }

    /// Quake III's `PM_SlideMove`: move for `dt`, sliding along what is met (at most
    /// four times, stopping dead in a corner of three planes). True when something was met.
    fn slide(&mut self, tree: &BrushTree, gravity: bool, dt: f64) -> bool {
        let mut end_velocity = self.velocity;
        if gravity {
            end_velocity.z -= GRAVITY * dt;
            self.velocity.z = (self.velocity.z + end_velocity.z) * 0.5;
            if let Some(n) = self.ground {
                self.velocity = clip(self.velocity, n);
            }
        }
        let mut planes = [DVec3::ZERO; MAX_PLANES];
        let mut count = 0;
        if let Some(n) = self.ground {
            planes[0] = n;
            count = 1;
        }
        // Never turn back against the velocity.
        planes[count] = self.velocity.normalize_or_zero();
        count += 1;
        let mut time_left = dt;
        let mut bumps = 0;
        while bumps < 4 {
            let end = self.origin + self.velocity * time_left;
            let t = trace(tree, self.origin, end);
            if t.solid {
                self.velocity.z = 0.0;
                return true;
            }
            if t.fraction > 0.0 {
                self.origin = t.end;
            }
            if t.fraction >= 1.0 {
                break;
            }
            bumps += 1;
            time_left -= time_left * t.fraction;
            if count >= MAX_PLANES {
                self.velocity = DVec3::ZERO;
                return true;
            }
            // The same plane again: nudge off it (epsilon trouble on sloped planes).
            if planes[..count].iter().any(|p| t.normal.dot(*p) > 0.99) {
                self.velocity += t.normal;
                continue;
            }
            planes[count] = t.normal;
            count += 1;
            for i in 0..count {
                if self.velocity.dot(planes[i]) >= 0.1 {
                    continue; // not into this plane
                }
                let mut v = clip(self.velocity, planes[i]);
                let mut e = clip(end_velocity, planes[i]);
                for j in 0..count {
                    if j == i || v.dot(planes[j]) >= 0.1 {
                        continue;
                    }
                    v = clip(v, planes[j]);
                    e = clip(e, planes[j]);
                    if v.dot(planes[i]) >= 0.0 {
                        continue;
                    }
                    // Into both: along their crease.
                    let dir = planes[i].cross(planes[j]).normalize_or_zero();
                    v = dir * dir.dot(self.velocity);
                    e = dir * dir.dot(end_velocity);
                    if (0..count).any(|k| k != i && k != j && v.dot(planes[k]) < 0.1) {
                        self.velocity = DVec3::ZERO; // a corner of three planes
                        return true;
                    }
                }
                self.velocity = v;
                end_velocity = e;
                break;
            }
        }
        if gravity {
            self.velocity = end_velocity;
        }
        bumps != 0
    }
}

/// A player and the time not yet ticked: feed it frame times, it moves in whole ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walker {
    /// The player.
    pub player: Player,
    /// Where it spawned (respawned there after falling out of the level).
    pub start: DVec3,
    /// Seconds carried over to the next call.
    carry: f64,
    /// Ticks run so far.
    pub ticks: u64,
    /// Times it fell out of the level and was put back at the start.
    pub respawns: u32,
}

impl Walker {
    /// A walker spawned at `start` (see [`Player::spawn`]).
    pub fn new(tree: &BrushTree, start: DVec3) -> Walker {
        Walker { player: Player::spawn(tree, start), start, carry: 0.0, ticks: 0, respawns: 0 }
    }

    /// Run the ticks `seconds` of frame time hold (at most [`MAX_TICKS`]; the rest of a
    /// tick is carried to the next call). A player that falls more than its own height
    /// below the brushes' box is put back at the start. Returns the ticks run.
    pub fn advance(&mut self, tree: &BrushTree, intent: &Intent, seconds: f64) -> u32 {
        self.carry = (self.carry + seconds.max(0.0)).min(TICK * f64::from(MAX_TICKS));
        let mut n = 0;
        // A frame of exactly k ticks runs k, whatever the rounding of the sum.
        while self.carry >= TICK - 1e-9 {
            self.carry = (self.carry - TICK).max(0.0);
            self.player.tick(tree, intent, TICK);
            n += 1;
        }
        self.ticks += u64::from(n);
        let b = tree.bounds();
        if self.player.origin.z < b.min.z - (MAXS.z - MINS.z) {
            self.player = Player::spawn(tree, self.start);
            self.respawns += 1;
        }
        n
    }
}

#[cfg(test)]
mod tests;
