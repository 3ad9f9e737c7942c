//! The surface simplification on one file at several tolerances (issue 6):
//! `cargo run --release -p quarry-core --example simplify -- FILE [TOL...]`
//! prints, a tolerance, the triangles left, the seconds `mesh::simplify` took, the
//! deviation measured both ways and the collapses each rule refused.

use quarry_core::mesh::{SimplifyOptions, simplify};
use quarry_core::pipeline::{ConvertOptions, Input, read_inputs, surface};
use quarry_core::spatial::deviation;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: simplify FILE [TOL...]")?;
    let mut tols: Vec<f64> = args.map(|t| t.parse()).collect::<Result<_, _>>()?;
    if tols.is_empty() {
        tols = vec![0.005, 0.025, 0.05];
    }
    let opts = ConvertOptions::default();
    let input = Input::new(path.clone(), std::fs::read(&path)?);
    let (surveys, _) = read_inputs(&[input], &opts, &mut quarry_core::NoProgress)?;
    let mut warnings = Vec::new();
    let s = surface(&surveys, &opts, &mut quarry_core::NoProgress, &mut warnings)?;
    let mesh = s.mesh;
    println!("{} triangles, median edge {:.4}", mesh.triangles.len(), mesh.median_edge_length());
    // Roughness: each vertex's distance from the plane through its neighbours' centroid
    // along their area-weighted normal (what no collapse within a smaller tolerance can
    // remove).
    let mut normal = vec![quarry_core::DVec3::ZERO; mesh.vertices.len()];
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        let n = (b - a).cross(c - a);
        for k in 0..3 {
            normal[tri[k] as usize] += n;
            ring[tri[k] as usize].extend([tri[(k + 1) % 3], tri[(k + 2) % 3]]);
        }
    }
    let mut rough: Vec<f64> = (0..mesh.vertices.len())
        .filter(|&v| !ring[v].is_empty())
        .map(|v| {
            let n = normal[v].normalize_or_zero();
            let c = ring[v].iter().map(|&w| mesh.vertices[w as usize]).sum::<quarry_core::DVec3>()
                / ring[v].len() as f64;
            (mesh.vertices[v] - c).dot(n).abs()
        })
        .collect();
    rough.sort_by(f64::total_cmp);
    let q = |f: f64| rough[((rough.len() - 1) as f64 * f) as usize];
    println!(
        "roughness (vertex from its ring's plane): median {:.4}, 75% {:.4}, 90% {:.4}, 99% {:.4}",
        q(0.5),
        q(0.75),
        q(0.9),
        q(0.99)
    );
    for tol in tols {
        let start = Instant::now();
        let (out, r) = simplify(&mesh, &SimplifyOptions::new(tol));
        let secs = start.elapsed().as_secs_f64();
        let d = deviation(&mesh, &out);
        println!(
            "tol {tol}: {} -> {} ({:.2}x) in {secs:.3} s, deviation {:.4} (forward {:.4}, back {:.4}), border collapses {}, refused {:?}",
            r.triangles_before,
            r.triangles_after,
            r.triangles_before as f64 / r.triangles_after.max(1) as f64,
            d.max(),
            d.forward,
            d.back,
            r.border_collapses,
            r.refused
        );
    }
    Ok(())
}
