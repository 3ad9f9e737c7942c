//! The report of `quarry geometryinfo` (thesis 4.5): a readable text of sections (the
//! thesis's statistics block first) and the same as JSON whose keys name what they
//! hold. Further sections (tetrahedra, skeleton segments, junctions) are further
//! optional fields here and further [`Section`]s in [`GeometryReport::sections`].

use super::measures::Measures;
use crate::mesh::RepairReport;
use serde::Serialize;

/// What `geometryinfo` reports of one surface.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GeometryReport {
    /// The input's name.
    pub input: String,
    /// How the surface was made when the input held points only (e.g. `terrain
    /// (2.5D Delaunay)`), `None` when its faces were measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reconstructed: Option<String>,
    /// The statistics block: `points`, `faces`, `dimensions`, `area`, `volume`, ...
    #[serde(flatten)]
    pub measures: Measures,
    /// What repair changed before measuring, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repair: Option<RepairReport>,
    /// The skeleton and regions of a closed surface (thesis 3.1, 3.2), when computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skeleton: Option<SkeletonReport>,
}

/// The skeleton and volumetric thresholds of a closed surface (surface units).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SkeletonReport {
    /// Tetrahedra filling the surface.
    pub tetrahedra: usize,
    /// Skeleton nodes (junctions, corners and ends).
    pub nodes: usize,
    /// Nodes where three or more segments meet.
    pub junctions: usize,
    /// Nodes where two segments meet at an angle.
    pub corners: usize,
    /// Nodes where one segment ends.
    pub ends: usize,
    /// Straight segments between nodes.
    pub segments: usize,
    /// Portals between junction and segment regions (a hint brush each).
    pub portals: usize,
    /// Volume of the tetrahedra (the regions' sum).
    pub volume: f64,
    /// Area of the surface (the regions' sum).
    pub area: f64,
    /// Segments first (in segment order), then a junction region per node where two
    /// or more segments meet (junctions and corners), in node order.
    pub regions: Vec<RegionReport>,
}

/// One region of the solid: a segment's run between its portals, or a junction.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RegionReport {
    /// `segment` or `junction`.
    pub kind: &'static str,
    /// The segment's index, or the junction's node.
    pub index: u32,
    /// Its volume.
    pub volume: f64,
    /// Its part of the surface's area.
    pub area: f64,
    /// Length along the skeleton between its portals (0 for a junction).
    pub length: f64,
    /// Tetrahedra assigned to it.
    pub tetrahedra: usize,
    /// The smallest cross-section's area (a segment: across it between its portals; a
    /// junction: its smallest portal); `None` when no closed section was found.
    pub smallest_section: Option<f64>,
}

impl RegionReport {
    /// `Segment 3`, `Junction at node 5`.
    pub fn name(&self) -> String {
        if self.kind == "segment" {
            format!("Segment {}", self.index)
        } else {
            format!("Junction at node {}", self.index)
        }
    }
}

/// A titled block of the text report: rows of (name, value).
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Its heading.
    pub title: String,
    /// Its rows.
    pub rows: Vec<(String, String)>,
}

/// A number with `digits` decimals.
fn fixed(x: f64, digits: usize) -> String {
    format!("{x:.digits$}")
}

impl GeometryReport {
    /// The report's sections, in order: the statistics block (Table 5.2's rows: points,
    /// faces, dimensions, surface area, volume), the surface's closure, then repair.
    pub fn sections(&self) -> Vec<Section> {
        let m = &self.measures;
        let [x, y, z] = m.dimensions;
        let row = |k: &str, v: String| (k.to_string(), v);
        let mut stats = vec![
            row("Points", m.points.to_string()),
            row("Faces", m.faces.to_string()),
            row("Dimensions", format!("({}, {}, {})", fixed(x, 1), fixed(y, 1), fixed(z, 1))),
            row("Surface Area", fixed(m.area, 1)),
            row("Volume", m.volume.map_or_else(|| "N/A".to_string(), |v| fixed(v, 1))),
        ];
        if let Some(how) = &self.reconstructed {
            stats.insert(0, row("Reconstructed", how.clone()));
        }
        let [a, b, c] = m.min;
        let [d, e, f] = m.max;
        let mut surface = vec![
            row("Closed", if m.closed { "yes".into() } else { "no".into() }),
            row("Border edges", m.border_edges.to_string()),
            row("Non-manifold edges", m.non_manifold_edges.to_string()),
            row("Lowest corner", format!("({a}, {b}, {c})")),
            row("Highest corner", format!("({d}, {e}, {f})")),
            row("Area (full)", format!("{}", m.area)),
        ];
        if let Some(v) = m.volume {
            surface.push(row("Volume (full)", format!("{v}")));
            if m.inward {
                surface.push(row("Normals", "inward (the volume's sign is reversed)".into()));
            }
        }
        let mut out = vec![
            Section { title: format!("Statistics of {}", self.input), rows: stats },
            Section { title: "Surface".into(), rows: surface },
        ];
        if let Some(r) = &self.repair {
            let rows = r
                .lines()
                .into_iter()
                .map(|l| match l.split_once(": ") {
                    Some((k, v)) => (k.to_string(), v.to_string()),
                    None => (String::new(), l),
                })
                .collect();
            out.push(Section { title: "Repair".into(), rows });
        }
        if let Some(k) = &self.skeleton {
            let segments = k.regions.iter().filter(|g| g.kind == "segment").count();
            out.push(Section {
                title: "Skeleton and regions".into(),
                rows: vec![
                    row("Tetrahedra", k.tetrahedra.to_string()),
                    row(
                        "Nodes",
                        format!(
                            "{} ({} junctions, {} corners, {} ends)",
                            k.nodes, k.junctions, k.corners, k.ends
                        ),
                    ),
                    row("Junctions", k.junctions.to_string()),
                    row("Segments", k.segments.to_string()),
                    row(
                        "Regions",
                        format!(
                            "{} ({segments} segments, {} junctions)",
                            k.regions.len(),
                            k.regions.len() - segments
                        ),
                    ),
                    row("Portals", k.portals.to_string()),
                    row("Volume (tetrahedra)", fixed(k.volume, 1)),
                    row("Area (regions)", fixed(k.area, 1)),
                ],
            });
            let rows = k
                .regions
                .iter()
                .map(|g| {
                    let smallest = g.smallest_section.map_or_else(|| "-".to_string(), |a| fixed(a, 2));
                    let length = if g.kind == "segment" {
                        format!(", length {}", fixed(g.length, 1))
                    } else {
                        String::new()
                    };
                    (
                        g.name(),
                        format!(
                            "volume {}, area {}, smallest cross-section {smallest}{length}",
                            fixed(g.volume, 1),
                            fixed(g.area, 1)
                        ),
                    )
                })
                .collect();
            out.push(Section { title: "Regions".into(), rows });
        }
        out
    }

    /// The readable text: each section's title, then its rows in two columns.
    pub fn text(&self) -> String {
        let mut out = String::new();
        for (i, s) in self.sections().iter().enumerate() {
            if i > 0 {
                out.push('\n');
            }
            out.push_str(&s.title);
            out.push('\n');
            let width = s.rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
            for (k, v) in &s.rows {
                out.push_str(&format!("{k:<width$}  {v}\n"));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statistics_block_reads_like_table_5_2() {
        let r = GeometryReport {
            input: "d.tss".into(),
            reconstructed: None,
            measures: Measures {
                points: 6813,
                faces: 13470,
                dimensions: [99.94, 120.36, 99.31],
                area: 103_455.71,
                volume: Some(25_219.44),
                closed: true,
                ..Measures::default()
            },
            repair: None,
            skeleton: None,
        };
        let text = r.text();
        assert!(
            text.starts_with(
                "Statistics of d.tss\nPoints        6813\nFaces         13470\nDimensions    (99.9, 120.4, 99.3)\n\
                 Surface Area  103455.7\nVolume        25219.4\n"
            ),
            "{text}"
        );
        let json = serde_json::to_value(&r).unwrap_or_default();
        assert_eq!(json["volume"], 25_219.44);
        assert_eq!(json["area"], 103_455.71);
        assert_eq!(json["dimensions"][1], 120.36);
        assert!(json.get("repair").is_none());
    }
}
