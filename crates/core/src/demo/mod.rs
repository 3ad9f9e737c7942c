//! Built-in generators with known answers. The same generators make the web app's
//! demo, the committed test fixtures and the benchmark inputs, so every figure can be
//! reproduced from a seed.
//!
//! - [`pit`]: a benched open pit with a haul ramp (a height field).
//! - [`tunnels`]: an underground tunnel network (three levels of drifts, a shaft and
//!   ramps) built as an exact closed polyhedral solid, sampled as points, with its
//!   enclosed volume and surface area.

mod pit;
mod room;
mod shapes;
mod tunnels;
mod union;

pub use pit::{PitOptions, las, pit, pit_points};
pub use room::{RoomOptions, room};
pub use shapes::{ChannelOptions, RidgeOptions, channel, ridge};
pub use tunnels::{
    Node, NodeKind, Segment, SegmentKind, TunnelLayout, TunnelOptions, Tunnels, tunnel_points, tunnels,
};
pub use union::{ConvexSolid, Polygon, UnionSolid};

/// splitmix64: small, fast and the same on every target. A uniform number in [0, 1).
pub(crate) fn next(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// A standard normal deviate (Box-Muller on [`next`]).
pub(crate) fn normal(state: &mut u64) -> f64 {
    let u = 1.0 - next(state); // (0, 1]
    let v = next(state);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}
