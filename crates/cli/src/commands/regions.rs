//! `points2tss --plan DIR`, `--region DIR K`, `--merge DIR`: the k-d regions of thesis
//! 2.4 as independent batch tasks. No worker protocol of our own: the plan is files
//! (a manifest and one points file per region), each region task reads its file and
//! writes one faces file, and the merge reads them all. Any batch engine that can run
//! `quarry points2tss --region DIR $INDEX` for every index runs it (docs/distributed.md:
//! a Kubernetes Indexed Job, a Slurm array).

use crate::status::Status;
use anyhow::{Context, Result, anyhow, bail};
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::mesh;
use quarry_core::pipeline::{ConvertOptions, Shape};
use quarry_core::reconstruct::regions::{
    About, MANIFEST_FORMAT, Manifest, Plan, PointFile, RegionFaces, RegionInput, RegionOptions, Regions,
    TerrainMesher, closed_from_merged, closed_plan, decode_faces, decode_points, encode_faces, encode_points,
    mesh_closed_leaf, mesh_leaf, plan_id, region_file_names, terrain_from_merged,
};
use quarry_core::reconstruct::{ClosedOptions, MaxEdge, Method, MethodChoice, TerrainOptions};
use quarry_core::{DVec3, Mesh, Survey};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's file name inside the plan's folder.
pub const MANIFEST: &str = "manifest.json";
/// The meshers the regions run: the 2.5D terrain (faces) and the closed
/// reconstruction (its Delaunay tetrahedra in the regions, the rest at the merge).
const METHODS: [&str; 2] = ["terrain", "closed"];

/// Write `bytes` to `path` through a temporary file and a rename, so that a killed
/// task leaves no half-written file behind (a batch engine's retry starts clean).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
}

/// A region plan file name: `region-0007.points` or `.faces`.
fn is_region_file(name: &str) -> bool {
    let Some(rest) = name.strip_prefix("region-") else { return false };
    let Some((num, ext)) = rest.split_once('.') else { return false };
    num.len() >= 4 && num.bytes().all(|b| b.is_ascii_digit()) && (ext == "points" || ext == "faces")
}

/// `--plan DIR`: split the cloud and write the plan.
pub fn plan(
    status: &Status,
    dir: &Path,
    input: &str,
    surveys: &[Survey],
    opts: &ConvertOptions,
    margin: Option<f64>,
) -> Result<()> {
    let mut ropts = match opts.regions {
        Regions::Off => bail!(
            "--plan splits the cloud into regions: give --regions N (the most points per region) or --regions auto, not off"
        ),
        Regions::Auto => RegionOptions::default(),
        Regions::MaxPoints(n) => RegionOptions::with_max_points(n),
    };
    if let Some(m) = margin {
        ropts = ropts.with_margin(m);
    }
    // Combined as the one-process run combines them.
    let mut copts = CombineOptions::default();
    copts.merge_distance = opts.merge_distance;
    let cloud = cloud::combine(surveys, &copts);
    if cloud.duplicates_removed > 0 {
        status.line(format_args!("Removed {} repeated points", cloud.duplicates_removed));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot make the plan folder {}", dir.display()))?;
    // Files of an earlier plan in the same folder would only be refused later.
    let mut stale = 0;
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name == MANIFEST || is_region_file(&name) {
            std::fs::remove_file(entry.path())
                .with_context(|| format!("cannot remove {} of an earlier plan", entry.path().display()))?;
            stale += 1;
        }
    }
    if stale > 0 {
        status.line(format_args!("Removed {stale} files of an earlier plan from {}", dir.display()));
    }

    let choice = MethodChoice::new(opts.method, &cloud.points);
    let (method, plan, settings) = if choice.method == Method::Closed {
        let plan = closed_plan(&cloud.points, &ropts)
            .map_err(|e| anyhow!("cannot plan the closed reconstruction of {input}: {e}"))?;
        (METHODS[1], plan, BTreeMap::new())
    } else {
        let settings: BTreeMap<String, String> = [("max_edge".to_string(), opts.max_edge.to_string())].into();
        (METHODS[0], Plan::new(&cloud.points, &TerrainMesher, &ropts), settings)
    };
    status.verbose(1, format_args!("Method: {method}"));
    let id = plan_id(&cloud.points, method, &settings, ropts.max_points, ropts.margin);
    let n = plan.leaves.len();
    let mut borders = Vec::with_capacity(n);
    for (k, leaf) in plan.leaves.iter().enumerate() {
        let region = plan.gather(&cloud.points, k, &leaf.covered);
        borders.push(region.border());
        let path = dir.join(region_file_names(k).0);
        write_atomic(&path, &encode_points(&id, k, n, &region))?;
    }
    let about = About {
        id: id.clone(),
        method: method.into(),
        settings,
        input: input.into(),
        origin: cloud.origin,
        duplicates_removed: cloud.duplicates_removed,
    };
    let manifest = Manifest::new(&plan, about, &borders);
    let json = serde_json::to_vec_pretty(&manifest).context("cannot encode the manifest")?;
    // The manifest last: a folder with a manifest holds a whole plan.
    write_atomic(&dir.join(MANIFEST), &json)?;
    let d = dir.display();
    status.line(format_args!(
        "{d}/{MANIFEST}: plan {id}, {} points in {n} regions of at most {} points ({} border points at {} spacings)",
        cloud.points.len(),
        ropts.max_points,
        borders.iter().sum::<usize>(),
        ropts.margin
    ));
    status.line(format_args!(
        "Next: `quarry points2tss --region {d} K` for K = 0 to {}, then `quarry points2tss --merge {d} -o OUT.tss`",
        n.saturating_sub(1)
    ));
    Ok(())
}

/// Read and check `DIR/manifest.json`.
fn read_manifest(dir: &Path) -> Result<Manifest> {
    let path = dir.join(MANIFEST);
    let d = dir.display();
    let bytes = std::fs::read(&path).map_err(|e| {
        anyhow!(
            "cannot read {} ({e}): {d} holds no region plan; write one with `quarry points2tss --plan {d} INPUT`",
            path.display()
        )
    })?;
    let manifest: Manifest = serde_json::from_slice(&bytes).map_err(|e| {
        anyhow!(
            "{} is not a region plan (line {}, column {}: {e}); write the plan again with `quarry points2tss --plan {d} INPUT`",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    if manifest.format != MANIFEST_FORMAT {
        bail!(
            "{} is a `{}` plan; this quarry reads `{MANIFEST_FORMAT}`: write the plan again with this quarry",
            path.display(),
            manifest.format
        );
    }
    if !METHODS.contains(&manifest.method.as_str()) {
        bail!(
            "{} was planned for the `{}` method, which this quarry cannot mesh in regions",
            path.display(),
            manifest.method
        );
    }
    if manifest.regions.is_empty() {
        bail!("{} lists no regions: write the plan again", path.display());
    }
    Ok(manifest)
}

/// The plan's folder, the file name and what to run when a file is bad.
fn replan(dir: &Path) -> String {
    format!("write the plan again with `quarry points2tss --plan {} INPUT`", dir.display())
}

/// Read and check region `k`'s points file.
fn read_points(dir: &Path, manifest: &Manifest, k: usize) -> Result<PointFile> {
    let path: PathBuf = dir.join(&manifest.regions[k].points_file);
    let p = path.display();
    let bytes = std::fs::read(&path).map_err(|e| anyhow!("cannot read {p} ({e}): {}", replan(dir)))?;
    let file = decode_points(&bytes).map_err(|e| anyhow!("{p}: {e}; {}", replan(dir)))?;
    let n = manifest.regions.len();
    if file.plan != manifest.plan {
        bail!("{p} belongs to plan {}, but {MANIFEST} is plan {}: {}", file.plan, manifest.plan, replan(dir));
    }
    if (file.region, file.regions) != (k, n) {
        bail!("{p} holds region {} of {}, not region {k} of {n}: {}", file.region, file.regions, replan(dir));
    }
    let owned = file.points.iter().filter(|q| q.2).count();
    if owned != manifest.regions[k].owned {
        bail!(
            "{p} holds {owned} points of its own, {MANIFEST} says {}: {}",
            manifest.regions[k].owned,
            replan(dir)
        );
    }
    if let Some(q) = file.points.iter().find(|q| q.0 as usize >= manifest.points) {
        bail!("{p} names point {}, but the plan has {} points: {}", q.0, manifest.points, replan(dir));
    }
    Ok(file)
}

/// `--region DIR K`: mesh one region and write its faces file.
pub fn mesh_region(status: &Status, dir: &Path, k: usize) -> Result<()> {
    let manifest = read_manifest(dir)?;
    let n = manifest.regions.len();
    if k >= n {
        bail!("--region {} {k}: the plan has {n} regions, numbered 0 to {}", dir.display(), n - 1);
    }
    let own = read_points(dir, &manifest, k)?;
    let frame = manifest.frame();
    let (cell, first) = (manifest.cell(k), manifest.covered(k));
    let mut neighbours: BTreeMap<usize, PointFile> = BTreeMap::new();
    let gather = |covered: &[quarry_core::geom::Aabb]| -> Result<RegionInput> {
        if covered == first.as_slice() {
            return Ok(own.input(cell, first.clone()));
        }
        // A wider border: the points of every region whose cell meets a new box.
        for b in covered {
            for j in manifest.regions_meeting(b) {
                if j != k && !neighbours.contains_key(&j) {
                    neighbours.insert(j, read_points(dir, &manifest, j)?);
                }
            }
        }
        let theirs =
            neighbours.values().flat_map(|f| f.points.iter().filter(|q| q.2).map(|q| (q.0, q.1, false)));
        Ok(RegionInput::collect(k, cell, covered.to_vec(), &frame, own.points.iter().copied().chain(theirs)))
    };
    let context = || format!("cannot mesh region {k} of {}", dir.display());
    let (bytes, border, count, widenings, what) = if manifest.method == METHODS[1] {
        let (cells, w): (RegionFaces<4>, usize) =
            mesh_closed_leaf(&frame, first.clone(), gather).with_context(context)?;
        (encode_faces(&manifest.plan, n, &cells, w), cells.border, cells.triangles.len(), w, "tetrahedra")
    } else {
        let (faces, w) = mesh_leaf(&frame, &TerrainMesher, first.clone(), gather).with_context(context)?;
        (encode_faces(&manifest.plan, n, &faces, w), faces.border, faces.triangles.len(), w, "faces")
    };
    let path = dir.join(&manifest.regions[k].faces_file);
    write_atomic(&path, &bytes)?;
    let owned = manifest.regions[k].owned;
    status.line(format_args!("Region {k} of {n}: {owned} points and {border} border points, {count} {what}"));
    if widenings > 0 {
        let times = match widenings {
            1 => "once".to_string(),
            2 => "twice".to_string(),
            n => format!("{n} times"),
        };
        status.line(format_args!(
            "Region {k}: border widened {times} (read {} neighbouring region files)",
            neighbours.len()
        ));
    }
    status.line(format_args!("{} contains {count} {what}", path.display()));
    Ok(())
}

/// What `--merge` gives: the surface as one process makes it.
pub struct MergedSurface {
    /// The oriented surface (points relative to `origin`).
    pub mesh: Mesh,
    /// The cloud's origin.
    pub origin: DVec3,
}

/// `--merge DIR`: every region's faces -> the surface.
pub fn merge(status: &Status, dir: &Path) -> Result<MergedSurface> {
    let manifest = read_manifest(dir)?;
    let (n, count) = (manifest.regions.len(), manifest.points);
    let d = dir.display();
    let mut points = vec![DVec3::ZERO; count];
    let mut owner = vec![u32::MAX; count];
    let mut files = Vec::with_capacity(n);
    let mut missing = Vec::new();
    for k in 0..n {
        let file = read_points(dir, &manifest, k)?;
        for &(id, p, owned) in &file.points {
            if !owned {
                continue;
            }
            let o = &mut owner[id as usize];
            if *o != u32::MAX {
                bail!(
                    "point {id} is owned by regions {} and {k}: the region files of {d} are not one plan; {}",
                    *o,
                    replan(dir)
                );
            }
            *o = k as u32;
            points[id as usize] = p;
        }
        let path = dir.join(&manifest.regions[k].faces_file);
        let Ok(bytes) = std::fs::read(&path) else {
            missing.push(k);
            continue;
        };
        files.push((path, bytes));
    }
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(|k| k.to_string()).collect();
        bail!(
            "{} of {n} regions of {d} have no faces file yet (region {}): mesh them first with `quarry points2tss --region {d} K`",
            missing.len(),
            list.join(", ")
        );
    }
    if let Some(lost) = owner.iter().position(|&o| o == u32::MAX) {
        bail!("no region of {d} holds point {lost} of the plan's {count}: {}", replan(dir));
    }
    let said = |border: usize, widened: usize| {
        status.line(format_args!(
            "Merged {n} regions of {} ({count} points, {border} border points, {widened} widened)",
            manifest.input
        ));
        if manifest.duplicates_removed > 0 {
            status.line(format_args!("Removed {} repeated points", manifest.duplicates_removed));
        }
    };
    if manifest.method == METHODS[1] {
        let (cells, widened) = decode_all::<4>(dir, &manifest, &files)?;
        let merged = quarry_core::reconstruct::regions::merge(cells, n, count)
            .with_context(|| format!("cannot merge the regions of {d}"))?;
        said(merged.stats.border_points, widened);
        let (raw, _, mut warnings) = closed_from_merged(&points, merged, &ClosedOptions::default())
            .with_context(|| format!("cannot reconstruct {}", manifest.input))?;
        let repair = ConvertOptions::default().repair_options_for(Shape::Closed);
        let (mesh, _, w) = mesh::repair(raw, &repair);
        warnings.extend(w);
        status.warnings(&warnings);
        return Ok(MergedSurface { mesh, origin: DVec3::from_array(manifest.origin) });
    }
    let (faces, widened) = decode_all::<3>(dir, &manifest, &files)?;
    let merged = quarry_core::reconstruct::regions::merge(faces, n, count)
        .with_context(|| format!("cannot merge the regions of {d}"))?;
    said(merged.stats.border_points, widened);
    let mut terrain = TerrainOptions::default();
    if let Some(m) = manifest.settings.get("max_edge") {
        terrain.max_edge =
            m.parse::<MaxEdge>().map_err(|e| anyhow!("{d}/{MANIFEST}: max_edge {e}; {}", replan(dir)))?;
    }
    let (raw, mut warnings) = terrain_from_merged(&points, merged, &terrain)
        .with_context(|| format!("cannot triangulate {}", manifest.input))?;
    let (mesh, _, w) = mesh::repair(raw, &mesh::RepairOptions::default());
    warnings.extend(w);
    status.warnings(&warnings);
    Ok(MergedSurface { mesh, origin: DVec3::from_array(manifest.origin) })
}

/// Decode and check every region's faces (`N` = 3) or tetrahedra (`N` = 4) file, in
/// region order; also counts the regions that widened.
fn decode_all<const N: usize>(
    dir: &Path,
    manifest: &Manifest,
    files: &[(PathBuf, Vec<u8>)],
) -> Result<(Vec<RegionFaces<N>>, usize)> {
    let (d, n) = (dir.display(), manifest.regions.len());
    let mut out = Vec::with_capacity(files.len());
    let mut widened = 0;
    for (k, (path, bytes)) in files.iter().enumerate() {
        let p = path.display();
        let rerun = format!("mesh it again with `quarry points2tss --region {d} {k}`");
        let file = decode_faces::<N>(bytes).map_err(|e| anyhow!("{p}: {e}; {rerun}"))?;
        if file.plan != manifest.plan {
            bail!("{p} belongs to plan {}, but {MANIFEST} is plan {}: {rerun}", file.plan, manifest.plan);
        }
        if (file.faces.leaf, file.regions) != (k, n) {
            bail!("{p} holds region {} of {}, not region {k} of {n}: {rerun}", file.faces.leaf, file.regions);
        }
        widened += usize::from(file.widenings > 0);
        out.push(file.faces);
    }
    Ok((out, widened))
}

#[cfg(test)]
mod tests {
    #[test]
    fn region_file_names_are_recognised() {
        assert!(super::is_region_file("region-0007.points"));
        assert!(super::is_region_file("region-12345.faces"));
        assert!(!super::is_region_file("region-7.points"));
        assert!(!super::is_region_file("region-0007.points.tmp-3"));
        assert!(!super::is_region_file("pit.points"));
    }
}
