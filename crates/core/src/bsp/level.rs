//! The leak search of a built level: the query the solid stage's limits imply.

use super::{BrushTree, LeakError, LeakOptions, LeakQuery, LeakSearch, Outside, Refine, find_leak};
use crate::geom::DVec3;
use crate::solid::{self, Built, Level};

/// The player start of a level (its `info_player_start` origin, map units).
pub fn player_start(level: &Level) -> Option<DVec3> {
    let e = level.entities.iter().find(|e| e.classname == "info_player_start")?;
    let (_, origin) = e.keys.iter().find(|(k, _)| k == "origin")?;
    let v: Vec<f64> = origin.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    (v.len() == 3).then(|| DVec3::new(v[0], v[1], v[2]))
}

/// Flood `built`'s level from its player start (thesis 2.7) inside its hull: an
/// extruded closed surface leaks when the flood reaches the space next to the hull, an
/// intruded one when it gets under the surface (round the rim's curtain or through a
/// hole), an extruded open one (the player under it) when it gets over its prisms.
/// Near the surface's openings, where gaps open, cells go down to a quarter of the
/// opening's width (at least `opts.fine`).
///
/// # Errors
/// The level has no player start, the start is in a brush or outside the hull, or the
/// octree grew past `opts.max_cells`.
pub fn search_level(built: &Built, opts: &LeakOptions) -> Result<LeakSearch, LeakError> {
    let level = &built.level;
    let start = player_start(level).ok_or(LeakError::NoStart)?;
    let tree = BrushTree::new(&level.brushes);
    let curtain = (!built.limits.curtain.is_empty()).then(|| BrushTree::new(&built.limits.curtain));
    let reach = 2.0 * built.offset * level.units.scale + opts.cell;
    // A quarter of a hole's width finds it, also where the prisms round it narrow it.
    let refine: Vec<Refine> = built
        .limits
        .openings
        .iter()
        .map(|o| Refine {
            bounds: o.bounds.expanded(reach),
            cell: (o.width / 4.0).clamp(opts.fine, opts.cell),
        })
        .collect();
    let query = LeakQuery {
        start,
        domain: level.bounds.expanded(-solid::HULL_THICKNESS),
        outside: match (built.intruded, built.limits.rim.is_empty()) {
            (true, _) => Outside::BelowSurface,
            (false, false) => Outside::AboveSurface,
            (false, true) => Outside::Boundary,
        },
        refine: &refine,
        blockers: curtain.as_ref(),
        within: &built.limits.rim,
    };
    find_leak(&tree, &query, opts)
}
