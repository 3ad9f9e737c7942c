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
//!   under [`LUXELS`] luxels (a 600 m pit at 32 units/m had about 1.1 million). Every drawn
//!   face also gets a lightmap of its own, about [`FACE_LUXELS`] luxels however small:
//!   pdal_4_6_crop's 13,191 prisms had 662,226 luxels at scale 2, 269,480 at 4 and
//!   139,120 at 8, so its faces alone hold about 130,000, and the scale counts them.
//! - `gridsize` (light.cpp `SetupGrid`): the light grid (64 64 128 by default, capped at
//!   1,048,576 points) that lights players and items; every point is traced to every
//!   light. Here the default is doubled until the level holds at most [`GRID_POINTS`].
//! - The sky's area lights (light_bounce.cpp `RadCreateDiffuseLights`): a sky shader with
//!   `q3map_surfacelight` (every sky OpenArena and Quake III ship has one) becomes one area
//!   light per 999 x 999 units of sky (`defaultLightSubdivide`, a constant, no key moves
//!   it), and every luxel and grid point is traced to every light. The sky over a level
//!   130,000 units across made 99,152 lights and `-light -fast` ran for minutes; a 16,000
//!   unit pit has about 1,500. So over an open level (a sky hull) the grid and the
//!   lightmap scale also keep grid points x lights under [`GRID_TRACES`] and luxels x
//!   lights under [`LUXEL_TRACES`] (the pit shell's figures: `-light -fast` in about 5 s
//!   of CPU).

use crate::geom::Aabb;

/// Vis blocks along the level's longest side, at most.
pub const BLOCKS_ALONG: f64 = 2.0;
/// q3map2's default block size, the smallest used.
pub const DEFAULT_BLOCK: f64 = 1024.0;
/// Lightmap texels (luxels) over the lit surface, at most.
pub const LUXELS: f64 = 262_144.0;
/// Luxels a drawn face takes whatever its size (its own lightmap's smallest size;
/// measured 10-11 a prism on pdal_4_6_crop).
pub const FACE_LUXELS: f64 = 10.0;
/// q3map2's default lightmap sample size (map units a luxel).
pub const SAMPLE_SIZE: f64 = 16.0;
/// Light grid points over the level, at most.
pub const GRID_POINTS: f64 = 65_536.0;
/// q3map2's default light grid cell.
pub const DEFAULT_GRID: [f64; 3] = [64.0, 64.0, 128.0];
/// q3map2's area-light subdivision (units), `defaultLightSubdivide`.
pub const LIGHT_SUBDIVIDE: f64 = 999.0;
/// Sky area lights per 999 x 999 units of sky: measured 1.3-4.3 on the corpus levels (the
/// sky faces are cut into triangles and at structural splits before they are subdivided).
pub const LIGHTS_PER_CELL: f64 = 3.0;
/// Light-grid points times lights, at most.
pub const GRID_TRACES: f64 = 5.0e7;
/// Luxels times lights, at most.
pub const LUXEL_TRACES: f64 = 2.0e8;

/// The sky's area lights over a sky hull of `size` (map units): its top and four walls.
pub fn sky_lights(size: crate::geom::DVec3) -> f64 {
    let sky = size.x * size.y + 2.0 * (size.x + size.y) * size.z;
    (LIGHTS_PER_CELL * sky / (LIGHT_SUBDIVIDE * LIGHT_SUBDIVIDE)).ceil()
}

/// The keys for a level of `bounds` (map units) whose lit (drawn) surface has `area`
/// square map units in `faces` drawn faces, in the order written; `sky`: the hull's
/// inside is sky (an open level).
pub fn compile_keys(bounds: &Aabb, area: f64, faces: usize, sky: bool) -> Vec<(String, String)> {
    let size = bounds.size();
    let longest = size.max_element().max(1.0);
    let block = pow2_at_least((longest / BLOCKS_ALONG).max(DEFAULT_BLOCK));
    let lights = if sky { sky_lights(size).max(1.0) } else { 1.0 };
    let max_luxels = LUXELS.min(LUXEL_TRACES / lights);
    let scale = lightmap_scale(area, faces as f64 * FACE_LUXELS, max_luxels);
    let points = |k: f64| (0..3).map(|i| (size[i] / (DEFAULT_GRID[i] * k)).floor() + 1.0).product::<f64>();
    let max_points = GRID_POINTS.min(GRID_TRACES / lights);
    let mut k = 1.0;
    while points(k) > max_points && k < 1024.0 {
        k *= 2.0;
    }
    let grid = DEFAULT_GRID.map(|g| format!("{}", g * k));
    vec![
        ("_blocksize".into(), format!("{block}")),
        ("_lightmapscale".into(), format!("{scale}")),
        ("gridsize".into(), grid.join(" ")),
    ]
}

/// The smallest power of two scale whose luxels, `area / (16 scale)^2` plus the faces'
/// own `floor`, are at most `max`; where the floor alone is over it, the scale past
/// which the area's luxels are under a tenth of the floor (coarser buys nothing).
fn lightmap_scale(area: f64, floor: f64, max: f64) -> f64 {
    let of_area = |s: f64| area / (SAMPLE_SIZE * s).powi(2);
    let mut s = 1.0;
    while s < 65_536.0 && of_area(s) + floor > max && of_area(s) > 0.1 * floor {
        s *= 2.0;
    }
    s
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
        compile_keys(&b, area, 0, false)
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

    #[test]
    fn a_sky_over_the_whole_world_coarsens_grid_and_lightmaps_by_its_lights() {
        // ezdxf_3dface_r2018: 130,101 x 113,618 x 16,368 units under sky; q3map2 made
        // 99,152 area lights of it and `-light -fast` ran past 120 s.
        let size = DVec3::new(130_101.0, 113_618.0, 16_368.0);
        assert_eq!(sky_lights(size), 68_418.0);
        let b = Aabb { min: DVec3::ZERO, max: size };
        let area = 2.0e9;
        let k = compile_keys(&b, area, 0, true);
        // Grid: at most 5e7 / 68,418 = 730 points: 1,792 at 64x the default cell,
        // 224 at 128x.
        assert_eq!(key(&k, "gridsize"), "8192 8192 16384");
        // Luxels: 2e9 / 256 = 7.8 M; at most 2e8 / 68,418 = 2,923: scale >= 51.7 -> 64.
        assert_eq!(key(&k, "_lightmapscale"), "64");
        // Without a sky (caulk hull) only the plain budgets apply.
        let k = compile_keys(&b, area, 0, false);
        assert_eq!(key(&k, "_lightmapscale"), "8");
    }

    #[test]
    fn the_pit_shell_keeps_its_figures_under_its_sky() {
        // kirra_pitshell_3dface_r2000: 15,636 x 19,197 x 4,068 units; 1,496 lights measured.
        let size = DVec3::new(15_636.0, 19_197.0, 4_068.0);
        assert_eq!(sky_lights(size), 1_755.0);
        let b = Aabb { min: DVec3::ZERO, max: size };
        let k = compile_keys(&b, 1.2e8, 273, true);
        // 468,750 luxels at the default; at most 2e8 / 1,755 = 113,960: scale 2.03 -> 4.
        assert_eq!(key(&k, "_lightmapscale"), "4");
        // At most 5e7 / 1,755 = 28,490 points: 37,200 at 256 256 512, 4,712 at 512.
        assert_eq!(key(&k, "gridsize"), "512 512 1024");
    }

    #[test]
    fn many_small_faces_coarsen_the_lightmaps_by_their_own_luxels() {
        // pdal_4_6_crop: 13,191 prisms under sky; q3map2 counted 662,226 luxels at scale
        // 2 (light 23.3 s of CPU), 269,480 at 4 and 139,120 at 8 (10.4 s).
        let size = DVec3::new(24_000.0, 24_000.0, 2_000.0);
        let b = Aabb { min: DVec3::ZERO, max: size };
        let area = 5.6e8;
        // The area alone: 5.6e8 / 256 = 2,187,500 luxels at scale 1, 136,719 at 4 and
        // 34,180 at 8. Under sky (2,309 lights: at most 2e8 / 2,309 = 86,618): 8.
        assert_eq!(sky_lights(size), 2_309.0);
        let plain = compile_keys(&b, area, 0, true);
        assert_eq!(key(&plain, "_lightmapscale"), "8");
        // Without a sky (at most 262,144) the area alone asks for 4 ...
        assert_eq!(key(&compile_keys(&b, area, 0, false), "_lightmapscale"), "4");
        // ... but 13,191 faces hold 131,910 luxels of their own: 136,719 + 131,910 is
        // over 262,144, so 8 (34,180 + 131,910).
        assert_eq!(key(&compile_keys(&b, area, 13_191, false), "_lightmapscale"), "8");
        // Faces whose own 265,000 luxels are over the budget alone: no coarser than where
        // the area's are under a tenth of them (34,180 at 8 is not; 8,545 at 16 is).
        assert_eq!(key(&compile_keys(&b, area, 26_500, false), "_lightmapscale"), "16");
    }
}
