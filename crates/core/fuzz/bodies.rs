//! The bodies of the fuzz targets, one function per target, shared by the cargo-fuzz
//! binaries (`fuzz_targets/*.rs`, nightly) and by the seeded smoke run that every
//! `cargo test` does (`crates/core/tests/fuzz_smoke.rs`, stable): the same checks on the
//! same reader calls. A body panics on what is a bug (a panic inside the reader, a
//! triangle indexing past the vertices, a non-finite vertex) and returns otherwise.

use quarry_core::Survey;
use quarry_core::read::{Classes, Format, ReadOptions, read, read_set};

/// A target's body: it panics on a bug and returns otherwise.
pub type Body = fn(&[u8]);

/// Every target: its name (as in `Cargo.toml` and `corpus/NAME/`) and its body.
pub const TARGETS: &[(&str, Body)] = &[
    ("read_dxf", read_dxf),
    ("read_dxf_curves", read_dxf_curves),
    ("read_points", read_points),
    ("read_ply", read_ply),
    ("read_obj", read_obj),
    ("read_stl", read_stl),
    ("read_las", read_las),
    ("read_str", read_str),
    ("read_dtm", read_dtm),
    ("read_aas", read_aas),
];

/// What a reader returns is well formed.
fn well_formed(survey: &Survey) {
    let n = survey.vertices.len();
    assert!(
        survey.triangles.iter().flatten().all(|&i| (i as usize) < n),
        "a triangle indexes past the vertices"
    );
    assert!(survey.vertices.iter().all(|v| v.is_finite()), "a non-finite vertex");
}

fn forced(name: &str, format: Format, data: &[u8], opts: &mut ReadOptions) {
    opts.format = Some(format);
    if let Ok(survey) = read(name, data, opts) {
        well_formed(&survey);
    }
}

/// Arbitrary bytes through the DXF reader (ASCII or binary), curves skipped.
pub fn read_dxf(data: &[u8]) {
    forced("fuzz.dxf", Format::Dxf, data, &mut ReadOptions::default());
}

/// The DXF reader with curves turned into points at a chord tolerance of 0.05.
pub fn read_dxf_curves(data: &[u8]) {
    let mut opts = ReadOptions::default();
    opts.chord = Some(0.05);
    forced("fuzz.dxf", Format::Dxf, data, &mut opts);
}

/// Text points, column layout detected.
pub fn read_points(data: &[u8]) {
    forced("fuzz.xyz", Format::Points, data, &mut ReadOptions::default());
}

/// PLY, ASCII or binary.
pub fn read_ply(data: &[u8]) {
    forced("fuzz.ply", Format::Ply, data, &mut ReadOptions::default());
}

/// Wavefront OBJ.
pub fn read_obj(data: &[u8]) {
    forced("fuzz.obj", Format::Obj, data, &mut ReadOptions::default());
}

/// STL, ASCII or binary.
pub fn read_stl(data: &[u8]) {
    forced("fuzz.stl", Format::Stl, data, &mut ReadOptions::default());
}

/// LAS/LAZ; the first byte's low bit picks all classes or ground only.
pub fn read_las(data: &[u8]) {
    let mut opts = ReadOptions::default();
    opts.classes = if data.first().is_some_and(|b| b & 1 == 1) { Classes::Ground } else { Classes::All };
    forced("fuzz.las", Format::Las, data, &mut opts);
}

/// Surpac string file, text or binary.
pub fn read_str(data: &[u8]) {
    forced("fuzz.str", Format::Str, data, &mut ReadOptions::default());
}

/// A Surpac DTM with its string file: the first two bytes (little-endian) say where the
/// DTM ends and the string file begins.
pub fn read_dtm(data: &[u8]) {
    let Some((head, rest)) = data.split_at_checked(2) else {
        return;
    };
    let at = usize::from(u16::from_le_bytes([head[0], head[1]])).min(rest.len());
    let (dtm, strings) = rest.split_at(at);
    if let Ok(set) = read_set(&[("fuzz.dtm", dtm), ("fuzz.str", strings)], &ReadOptions::default()) {
        for (_, survey) in set {
            well_formed(&survey);
        }
    }
}

/// The input of [`read_dtm`] for a DTM and its string file.
pub fn dtm_input(dtm: &[u8], strings: &[u8]) -> Vec<u8> {
    let at = u16::try_from(dtm.len()).unwrap_or(u16::MAX);
    let mut out = at.to_le_bytes().to_vec();
    out.extend_from_slice(&dtm[..usize::from(at)]);
    out.extend_from_slice(strings);
    out
}

/// bspc's bot navigation (.aas): read, then the bots' reach from two points (the second
/// from the data, so the analysis runs from inside areas too).
pub fn read_aas(data: &[u8]) {
    use quarry_core::DVec3;
    use quarry_core::bsp::aas::{Aas, analyse};
    if let Ok(aas) = Aas::read(data) {
        let inside = aas.areas.get(1).map_or(DVec3::ZERO, |a| a.center);
        for start in [DVec3::ZERO, inside] {
            if let Ok(r) = analyse(&aas, start) {
                assert!(
                    r.grounded_reached <= r.grounded
                        && r.floor_reached <= r.floor + 1e-6 * r.floor.abs().max(1.0)
                );
                let _ = r.lines(5);
            }
        }
    }
}
