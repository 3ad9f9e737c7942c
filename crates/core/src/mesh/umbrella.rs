//! The umbrella test (Adamy et al., thesis 2.5.2): the neighbours of a vertex of a
//! well-formed surface form one cycle through the triangles around it (an umbrella).
//! - Type 1: the neighbours form no cycle (a border vertex: left to hole filling).
//! - Type 2: one cycle, but some neighbours are off it (a fin or a loose fan).
//! - Type 3: more than one cycle (two sheets pinched together at the vertex).
//!
//! The offending triangles of types 2 and 3 (those off the cycle that is kept) are
//! removed; filling the holes this leaves closes the surface again.

use super::Mesh;
use serde::Serialize;

/// What the umbrella test found and removed.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct UmbrellaReport {
    /// Vertices whose neighbours form no cycle (border vertices).
    pub type1: usize,
    /// Vertices with one neighbour cycle and neighbours off it.
    pub type2: usize,
    /// Vertices with more than one neighbour cycle.
    pub type3: usize,
    /// Offending triangles removed (around type 2 and 3 vertices).
    pub removed: usize,
}

/// The kind of a vertex's umbrella.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Umbrella {
    /// One cycle through every neighbour.
    Disk,
    /// No cycle.
    Type1,
    /// One cycle, some neighbours off it.
    Type2,
    /// More than one cycle.
    Type3,
}

/// Vertex -> incident triangles, as a compressed table.
pub(super) struct Incidence {
    start: Vec<u32>,
    tris: Vec<u32>,
}

impl Incidence {
    pub(super) fn new(mesh: &Mesh) -> Incidence {
        let nv = mesh.vertices.len();
        let mut start = vec![0u32; nv + 1];
        for t in &mesh.triangles {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut tris = vec![0u32; 3 * mesh.triangles.len()];
        for (i, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                tris[fill[v as usize] as usize] = i as u32;
                fill[v as usize] += 1;
            }
        }
        Incidence { start, tris }
    }

    pub(super) fn of(&self, v: usize) -> &[u32] {
        &self.tris[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// Whether `classify` would call the umbrella of `v` a disk, without its allocations
/// (most vertices' umbrellas are): the link's edges, one per triangle, meet each
/// neighbour twice and go once round (connected, as many neighbours as triangles, all
/// of degree 2). `false` when it is not a disk or is too large to check here.
fn is_disk(mesh: &Mesh, v: u32, around: &[u32]) -> bool {
    const MAX: usize = 64;
    let k = around.len();
    if k == 0 || k > MAX {
        return false;
    }
    let mut ends = [[0u32; 2]; MAX];
    for (e, &t) in ends.iter_mut().zip(around) {
        let tri = mesh.triangles[t as usize];
        let p = tri.iter().position(|&x| x == v).unwrap_or(0);
        *e = [tri[(p + 1) % 3], tri[(p + 2) % 3]];
        if e[0] == v || e[1] == v {
            return false;
        }
    }
    let ends = &ends[..k];
    for x in ends.iter().flatten() {
        if ends.iter().flatten().filter(|&y| y == x).count() != 2 {
            return false;
        }
    }
    // Every neighbour of degree 2: the link is cycles; one cycle has all k edges.
    let mut used = [false; MAX];
    used[0] = true;
    let (start, mut cur, mut len) = (ends[0][0], ends[0][1], 1);
    while cur != start {
        let Some(j) = (0..k).find(|&j| !used[j] && (ends[j][0] == cur || ends[j][1] == cur)) else {
            return false;
        };
        used[j] = true;
        cur = if ends[j][0] == cur { ends[j][1] } else { ends[j][0] };
        len += 1;
    }
    len == k
}

/// Classify the umbrella of `v` (its incident triangles `around`); returns the kind and
/// the offending triangles (empty for a disk and for type 1).
fn classify(mesh: &Mesh, v: u32, around: &[u32]) -> (Umbrella, Vec<u32>) {
    // The link: per triangle the edge opposite v, between neighbour slots.
    let mut nb: Vec<u32> =
        around.iter().flat_map(|&t| mesh.triangles[t as usize]).filter(|&x| x != v).collect();
    nb.sort_unstable();
    nb.dedup();
    let slot = |x: u32| nb.binary_search(&x).unwrap_or(0);
    let links: Vec<[usize; 2]> = around
        .iter()
        .map(|&t| {
            let tri = mesh.triangles[t as usize];
            let k = tri.iter().position(|&x| x == v).unwrap_or(0);
            [slot(tri[(k + 1) % 3]), slot(tri[(k + 2) % 3])]
        })
        .collect();
    // Components by union-find.
    let mut parent: Vec<usize> = (0..nb.len()).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for &[a, b] in &links {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let comp: Vec<usize> = (0..nb.len()).map(|x| root(&mut parent, x)).collect();
    let mut verts = vec![0usize; nb.len()];
    let mut edges = vec![0usize; nb.len()];
    let mut degree = vec![0usize; nb.len()];
    for &c in &comp {
        verts[c] += 1;
    }
    for &[a, b] in &links {
        edges[comp[a]] += 1;
        degree[a] += 1;
        degree[b] += 1;
    }
    let roots: Vec<usize> = (0..nb.len()).filter(|&c| comp[c] == c).collect();
    let cycles: usize = roots.iter().map(|&c| (edges[c] + 1).saturating_sub(verts[c])).sum();
    let simple = |c: usize| edges[c] == verts[c] && (0..nb.len()).all(|x| comp[x] != c || degree[x] == 2);
    let in_comp = |i: usize, c: usize| comp[links[i][0]] == c;
    match cycles {
        0 => (Umbrella::Type1, Vec::new()),
        1 if roots.len() == 1 && simple(roots[0]) => (Umbrella::Disk, Vec::new()),
        1 => {
            // Keep the 2-core of the component with the cycle: strip neighbours of degree 1.
            let c = roots.iter().copied().find(|&c| edges[c] >= verts[c]).unwrap_or(roots[0]);
            let mut alive: Vec<bool> = (0..links.len()).map(|i| in_comp(i, c)).collect();
            let mut deg = vec![0usize; nb.len()];
            for (i, &[a, b]) in links.iter().enumerate() {
                if alive[i] {
                    deg[a] += 1;
                    deg[b] += 1;
                }
            }
            loop {
                let mut changed = false;
                for (i, &[a, b]) in links.iter().enumerate() {
                    if alive[i] && (deg[a] == 1 || deg[b] == 1) {
                        alive[i] = false;
                        deg[a] -= 1;
                        deg[b] -= 1;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
            let off = (0..links.len()).filter(|&i| !alive[i]).map(|i| around[i]).collect();
            (Umbrella::Type2, off)
        }
        _ => {
            // Keep the simple cycle of the most triangles (ties: the lowest triangle).
            let keep = roots.iter().copied().filter(|&c| simple(c)).max_by(|&a, &b| {
                let low = |c: usize| (0..links.len()).filter(|&i| in_comp(i, c)).map(|i| around[i]).min();
                edges[a].cmp(&edges[b]).then(low(b).cmp(&low(a)))
            });
            let off =
                (0..links.len()).filter(|&i| Some(comp[links[i][0]]) != keep).map(|i| around[i]).collect();
            (Umbrella::Type3, off)
        }
    }
}

/// Classify every vertex used by a triangle: the kinds, and the offending triangles of
/// the type 2 and 3 vertices (sorted, each once).
pub fn umbrellas(mesh: &Mesh) -> (Vec<(u32, Umbrella)>, Vec<u32>) {
    let inc = Incidence::new(mesh);
    let mut kinds = Vec::new();
    let mut off = Vec::new();
    for v in 0..mesh.vertices.len() {
        let around = inc.of(v);
        if around.is_empty() {
            continue;
        }
        if is_disk(mesh, v as u32, around) {
            continue;
        }
        let (kind, bad) = classify(mesh, v as u32, around);
        if kind != Umbrella::Disk {
            kinds.push((v as u32, kind));
        }
        off.extend(bad);
    }
    off.sort_unstable();
    off.dedup();
    (kinds, off)
}

/// The umbrella test: count the vertex types and, with `remove`, take out the
/// offending triangles of types 2 and 3.
pub fn umbrella(mesh: &mut Mesh, remove: bool) -> UmbrellaReport {
    let (kinds, off) = umbrellas(mesh);
    let count = |k: Umbrella| kinds.iter().filter(|x| x.1 == k).count();
    let mut report = UmbrellaReport {
        type1: count(Umbrella::Type1),
        type2: count(Umbrella::Type2),
        type3: count(Umbrella::Type3),
        removed: 0,
    };
    if remove && !off.is_empty() {
        let mut drop = vec![false; mesh.triangles.len()];
        off.iter().for_each(|&t| drop[t as usize] = true);
        let mut i = 0;
        mesh.triangles.retain(|_| {
            i += 1;
            !drop[i - 1]
        });
        report.removed = off.len();
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::DVec3;

    /// A fan of `n` triangles round vertex 0 at the origin, rim vertices `first..first+n`,
    /// closed (a disk) or open (a path), in the plane z = `z`.
    fn fan(v: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, centre: u32, n: u32, closed: bool, z: f64) {
        let first = v.len() as u32;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            v.push(DVec3::new(a.cos(), a.sin(), z));
        }
        let m = if closed { n } else { n - 1 };
        for k in 0..m {
            t.push([centre, first + k, first + (k + 1) % n]);
        }
    }

    fn kind_of(m: &Mesh, v: u32) -> Umbrella {
        umbrellas(m).0.iter().find(|x| x.0 == v).map_or(Umbrella::Disk, |x| x.1)
    }

    #[test]
    fn disk_border_fin_and_pinch_are_told_apart() {
        // A disk: the centre is fine, its rim vertices are type 1.
        let (mut v, mut t) = (vec![DVec3::ZERO], Vec::new());
        fan(&mut v, &mut t, 0, 6, true, 0.0);
        let m = Mesh::new(v.clone(), t.clone());
        assert_eq!(kind_of(&m, 0), Umbrella::Disk);
        assert_eq!(kind_of(&m, 1), Umbrella::Type1);
        let mut open = m.clone();
        open.triangles.pop();
        assert_eq!(kind_of(&open, 0), Umbrella::Type1);

        // A fin: one more triangle on edge 0-1 going up to a new vertex: type 2 at 0
        // (and at 1), and the fin is the offending triangle.
        let mut fin = m.clone();
        fin.vertices.push(DVec3::new(0.5, 0.0, 1.0));
        fin.triangles.push([0, 1, 7]);
        let (kinds, off) = umbrellas(&fin);
        assert!(kinds.contains(&(0, Umbrella::Type2)), "{kinds:?}");
        assert_eq!(off, vec![6]);
        let mut fixed = fin.clone();
        let r = umbrella(&mut fixed, true);
        assert_eq!((r.type2, r.type3, r.removed), (1, 0, 1));
        assert_eq!(fixed.triangles, m.triangles);

        // A pinch: two disks (one of 6, one of 5 triangles) sharing their centre: type 3,
        // the smaller umbrella is offending.
        fan(&mut v, &mut t, 0, 5, true, 1.0);
        let pinch = Mesh::new(v, t);
        let (kinds, off) = umbrellas(&pinch);
        assert_eq!(
            kinds.iter().filter(|k| k.1 == Umbrella::Type3).collect::<Vec<_>>(),
            vec![&(0, Umbrella::Type3)]
        );
        assert_eq!(off, (6..11).collect::<Vec<u32>>());
        let mut m2 = pinch.clone();
        let r = umbrella(&mut m2, false);
        assert_eq!((r.type1, r.type2, r.type3, r.removed), (11, 0, 1, 0));
        assert_eq!(m2, pinch);
    }
}
