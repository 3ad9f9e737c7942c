//! Worldspawn keys that keep q3map2's vis and light in proportion to the level: the
//! block size that cuts the level into vis clusters, the lightmap scale and the light
//! grid. Read from q3map2's source (netradiant-custom 2.5.17n):
//! - `_blocksize` (bsp.cpp `ProcessWorldModel`, facebsp.cpp `SelectSplitPlaneNum`): the
//!   structural BSP is split at every multiple of the block size before any brush plane
//!   is chosen, so a level W units wide gets at least (W / block)^2 clusters. The default
//!   1024 cut a 31,000-unit open pit into 9,984 clusters that all see each other (every
//!   prism is detail and the hull is a box: nothing structural occludes), and `-vis -fast`
//!   took 326 s for nothing. Here the block is the smallest power of two, at least 1024,
//!   that cuts the longest side into at most [`BLOCKS_ALONG`] pieces.
//! - `_lightmapscale` (map.cpp, surface.cpp `ClassifySurfaces`): multiplies the lightmap
//!   sample size (16 units by default): the luxel count falls with its square, and with
//!   it `-light`'s time. Here it is the smallest power of two that keeps the lit surface
//!   under [`LUXELS`] luxels (a 600 m pit at 32 units/m had about 1.1 million).
//! - `gridsize` (light.cpp `SetupGrid`): the light grid (64 64 128 by default, capped at
//!   1,048,576 points) that lights players and items; every point is traced to every
//!   light. Here the default is doubled until the level holds at most [`GRID_POINTS`].

use crate::geom::Aabb;

/// Vis blocks along the level's longest side, at most.
pub const BLOCKS_ALONG: f64 = 2.0;
/// q3map2's default block size, the smallest used.
pub const DEFAULT_BLOCK: f64 = 1024.0;
/// Lightmap texels (luxels) over the lit surface, at most.
pub const LUXELS: f64 = 262_144.0;
/// q3map2's default lightmap sample size (map units a luxel).
pub const SAMPLE_SIZE: f64 = 16.0;
/// Light grid points over the level, at most.
pub const GRID_POINTS: f64 = 65_536.0;
/// q3map2's default light grid cell.
pub const DEFAULT_GRID: [f64; 3] = [64.0, 64.0, 128.0];

/// The keys for a level of `bounds` (map units) whose lit (drawn) surface has `area`
/// square map units, in the order written.
pub fn compile_keys(bounds: &Aabb, area: f64) -> Vec<(String, String)> {
    let size = bounds.size();
    let longest = size.max_element().max(1.0);
    let block = pow2_at_least((longest / BLOCKS_ALONG).max(DEFAULT_BLOCK));
    let luxels = area / (SAMPLE_SIZE * SAMPLE_SIZE);
    let scale = pow2_at_least((luxels / LUXELS).sqrt().max(1.0));
    let points = |k: f64| (0..3).map(|i| (size[i] / (DEFAULT_GRID[i] * k)).floor() + 1.0).product::<f64>();
    let mut k = 1.0;
    while points(k) > GRID_POINTS && k < 1024.0 {
        k *= 2.0;
    }
    let grid = DEFAULT_GRID.map(|g| format!("{}", g * k));
    vec![
        ("_blocksize".into(), format!("{block}")),
        ("_lightmapscale".into(), format!("{scale}")),
        ("gridsize".into(), grid.join(" ")),
    ]
}

/// The smallest power of two at least `x` (x >= 1).
fn pow2_at_least(x: f64) -> f64 {
    let mut p = 1.0;
    while p < x && p < 65_536.0 {
        p *= 2.0;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::DVec3;

    fn keys(size: [f64; 3], area: f64) -> Vec<(String, String)> {
        let b = Aabb { min: DVec3::ZERO, max: DVec3::from_array(size) };
        compile_keys(&b, area)
    }

    fn key<'a>(k: &'a [(String, String)], name: &str) -> &'a str {
        &k.iter().find(|(n, _)| n == name).unwrap().1
    }

    #[test]
    fn a_small_level_keeps_q3map2_defaults() {
        let k = keys([1500.0, 1200.0, 400.0], 1500.0 * 1200.0);
        assert_eq!(key(&k, "_blocksize"), "1024");
        assert_eq!(key(&k, "_lightmapscale"), "1");
        assert_eq!(key(&k, "gridsize"), "64 64 128");
    }

    #[test]
    fn a_31000_unit_pit_gets_two_blocks_a_side_and_coarser_light() {
        // The contour pit of issue 6: 31,000 units across, about 9,984 clusters at 1024.
        let k = keys([31_000.0, 16_000.0, 3_000.0], 2.8e8);
        assert_eq!(key(&k, "_blocksize"), "16384");
        // 2.8e8 / 256 = 1.09 million luxels at the default: / 4 = 273k, / 16 = 68k.
        assert_eq!(key(&k, "_lightmapscale"), "4");
        // 485 x 251 x 24 points at 64 64 128; 4x coarser: 122 x 63 x 6 = 46,116.
        assert_eq!(key(&k, "gridsize"), "256 256 512");
    }
}
