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
