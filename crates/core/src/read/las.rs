//! LAS 1.0 to 1.4 (point formats 0 to 10) and LAZ (LASzip-compressed LAS).
//!
//! The header and its variable-length records are read by the `las` crate, LAZ points
//! are decompressed by the pure-Rust `laz` crate; the point records themselves are
//! decoded here, straight from the bytes into coordinates, in batches (memory: the
//! result, plus one batch). Coordinates are `raw * scale + offset` in `f64` with the
//! header's own scale and offset, so UTM coordinates keep every digit the file has.
//!
//! Before the `las` crate sees the header, its counts and offsets are checked against
//! the size of the file, so a damaged header gets an error naming the field rather than
//! a huge allocation. [`LasOptions`] filter by classification (ground only, class 2)
//! and thin (every n-th point).

use std::io::Cursor;

use super::{Classes, ReadError, ReadOptions, shown};
use crate::geom::DVec3;
use crate::progress::{Progress, Stage};
use crate::survey::{Survey, SurveyCounts, Warning};

/// Points decoded per batch (LAZ decompression and progress granularity).
const BATCH: usize = 1 << 16;

/// The ASPRS class of ground points.
pub const GROUND: u8 = 2;

fn err(file: &str, offset: usize, message: String) -> ReadError {
    ReadError {
        file: file.into(),
        line: Some(offset + 1),
        entity: None,
        message: format!("at byte offset {offset}: {message}"),
    }
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    b.get(at..at + 2).map(|s| u16::from_le_bytes([s[0], s[1]]))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    let s = b.get(at..at + 8)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(s);
    Some(u64::from_le_bytes(a))
}

/// What the raw header says, checked against the file's size.
struct Raw {
    version: (u8, u8),
    format: u8,
    record_len: u16,
    offset: u32,
    points: u64,
    compressed: bool,
}

/// The number of point records a LAS or LAZ header gives, read before any point (the
/// pipeline's memory estimate); `None` when `bytes` do not start with a LAS header.
pub fn header_points(bytes: &[u8]) -> Option<u64> {
    check_header("", bytes).ok().map(|raw| raw.points)
}

/// Checks the public header block's counts and offsets before anything is allocated.
fn check_header(name: &str, b: &[u8]) -> Result<Raw, ReadError> {
    if !b.starts_with(b"LASF") {
        return Err(err(
            name,
            0,
            format!(
                "expected a LAS file, which starts with 'LASF', found '{}'{}",
                shown(&b[..b.len().min(16)]),
                super::sniff(b).map(|k| format!(": the file looks like {k}")).unwrap_or_default()
            ),
        ));
    }
    let short = |field: &str, at: usize| {
        err(
            name,
            b.len(),
            format!(
                "the file ends at byte {} inside the LAS header (its {field} is at byte {at}): it is \
                 truncated",
                b.len()
            ),
        )
    };
    let version = (
        b.get(24).copied().ok_or_else(|| short("version", 24))?,
        b.get(25).copied().ok_or_else(|| short("version", 25))?,
    );
    let header_size = u16_at(b, 94).ok_or_else(|| short("header size", 94))?;
    let offset = u32_at(b, 96).ok_or_else(|| short("offset to point data", 96))?;
    let raw_format = *b.get(104).ok_or_else(|| short("point data format", 104))?;
    let record_len = u16_at(b, 105).ok_or_else(|| short("point record length", 105))?;
    let legacy = u32_at(b, 107).ok_or_else(|| short("number of point records", 107))?;
    if version.0 != 1 || version.1 > 4 {
        return Err(err(
            name,
            24,
            format!("LAS version {}.{}: this reader knows LAS 1.0 to 1.4", version.0, version.1),
        ));
    }
    let compressed = raw_format & 0x80 != 0 || raw_format & 0x40 != 0;
    let format = raw_format & 0x3F;
    if format > 10 {
        return Err(err(
            name,
            104,
            format!("point data format {format}: LAS defines formats 0 to 10; the file is damaged"),
        ));
    }
    if usize::from(header_size) > b.len() {
        return Err(short("header", usize::from(header_size)));
    }
    let mut points = u64::from(legacy);
    if version.1 >= 4 && header_size >= 375 {
        let count = u64_at(b, 247).ok_or_else(|| short("number of point records", 247))?;
        if count != 0 {
            points = count;
        }
        let evlrs = u32_at(b, 243).ok_or_else(|| short("number of EVLRs", 243))?;
        let first = u64_at(b, 235).ok_or_else(|| short("start of the first EVLR", 235))?;
        if evlrs > 0 {
            // The las crate reads the first extended VLR: its 60-byte header and data must fit.
            let len = usize::try_from(first).ok().and_then(|f| u64_at(b, f + 20).map(|l| (f, l)));
            match len {
                Some((f, l)) if l <= (b.len() - f.min(b.len())) as u64 => {}
                _ => {
                    return Err(err(
                        name,
                        235,
                        format!(
                            "the header puts an extended VLR at byte {first}, but it does not fit in \
                             the file's {} bytes: the file is truncated or damaged",
                            b.len()
                        ),
                    ));
                }
            }
        }
    }
    if record_len == 0 {
        return Err(err(name, 105, "point record length is 0: the file is damaged".into()));
    }
    if u64::from(offset) > b.len() as u64 {
        return Err(err(
            name,
            96,
            format!(
                "the point data starts at byte {offset}, past the end of the file ({} bytes): it is truncated",
                b.len()
            ),
        ));
    }
    let room = (b.len() - offset as usize) as u64;
    // Uncompressed records must all be there; compressed ones take at least a bit each.
    let fits = if compressed {
        points <= room.saturating_mul(32)
    } else {
        points.saturating_mul(u64::from(record_len)) <= room
    };
    if !fits {
        let whole = room / u64::from(record_len);
        let end = u64::from(offset) + whole * u64::from(record_len);
        return Err(err(
            name,
            b.len(),
            if compressed {
                format!(
                    "the header declares {points} points but the compressed point data has only {room} \
                     bytes: the LAZ file is truncated or its header is damaged"
                )
            } else {
                format!(
                    "the header declares {points} points of {record_len} bytes from byte {offset}, but \
                     the file holds only {whole} whole records: it is truncated at byte {} (inside \
                     point record {}, 1-based, which starts at byte {end}); export it again",
                    b.len(),
                    whole + 1
                )
            },
        ));
    }
    Ok(Raw { version, format, record_len, offset, points, compressed })
}

/// Checks the LAZ chunk table's place and size before the `laz` crate allocates it: the
/// offset at the start of the point data (or, when the writer could not update it, in
/// the last 8 bytes) and the number of chunks there.
fn check_chunk_table(
    name: &str,
    b: &[u8],
    start: usize,
    points: u64,
    chunk_size: u32,
) -> Result<(), ReadError> {
    let i64_at = |at: usize| u64_at(b, at).map(|v| v as i64);
    let damaged =
        |at: usize, what: String| err(name, at, format!("{what}: the LAZ file is damaged or truncated"));
    let mut off = i64_at(start)
        .ok_or_else(|| damaged(start, "the compressed point data has no chunk table offset".into()))?;
    if off <= start as i64 {
        off = b.len().checked_sub(8).and_then(i64_at).unwrap_or(0);
    }
    let off = usize::try_from(off).ok().filter(|&o| o > start && o + 8 <= b.len()).ok_or_else(|| {
        damaged(start, format!("the chunk table offset ({off}) is outside the file's {} bytes", b.len()))
    })?;
    let chunks = u64::from(u32_at(b, off + 4).unwrap_or(u32::MAX));
    let room = (b.len() - off) as u64;
    // Each chunk holds at least one point (fixed-size chunks: chunk_size, the last fewer)
    // and takes at least one bit of the table.
    let most = if chunk_size == u32::MAX || chunk_size == 0 {
        points
    } else {
        points.div_ceil(u64::from(chunk_size))
    };
    if chunks > most.max(1) + 1 || chunks > room * 8 + 16 {
        return Err(damaged(
            off + 4,
            format!("the chunk table lists {chunks} chunks for {points} points in {room} bytes"),
        ));
    }
    Ok(())
}

/// Byte offset of the classification within a record of `format`, and its mask.
fn class_field(format: u8) -> (usize, u8) {
    if format >= 6 { (16, 0xFF) } else { (15, 0x1F) }
}

/// Read a LAS or LAZ file.
///
/// # Errors
/// [`ReadError`] with the byte offset: not a LAS file, a header that does not fit the
/// file (truncated, damaged counts), point records cut off, LAZ data that does not
/// decompress, coordinates that are not finite, or more points than
/// [`ReadOptions::max_points`] allows.
pub fn read(
    name: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<Survey, ReadError> {
    let raw = check_header(name, bytes)?;
    let mut cursor = Cursor::new(bytes);
    let header = las::Header::new(&mut cursor).map_err(|e| {
        err(name, 0, format!("the LAS header cannot be read ({e}): the file is damaged or truncated"))
    })?;
    let n = header.number_of_points();
    if n != raw.points {
        return Err(err(
            name,
            107,
            format!("the header's point counts disagree ({n} and {}): the file is damaged", raw.points),
        ));
    }
    let fmt = header.point_format();
    let len = usize::from(fmt.len());
    if len != usize::from(raw.record_len) || fmt.to_u8().ok() != Some(raw.format) {
        return Err(err(
            name,
            105,
            format!(
                "point format {} with records of {} bytes is not what the header's fields say ({} bytes): \
                 the file is damaged",
                raw.format, len, raw.record_len
            ),
        ));
    }
    let every = opts.thin.max(1) as u64;
    let estimate = n / every;
    // Ground only: the header does not say how many are ground; counted after decoding.
    if let Some(max) = opts.max_points
        && opts.classes == Classes::All
        && estimate > max
    {
        return Err(ReadError {
            file: name.into(),
            line: None,
            entity: None,
            message: format!(
                "{n} points ({estimate} after thinning) are more than the {max} this conversion \
                 may hold (its memory limit): thin the cloud with the `thin` setting or keep ground \
                 points only with the `classes` setting"
            ),
        });
    }
    let t = *header.transforms();
    let (class_at, class_mask) = class_field(raw.format);
    let mut vertices: Vec<DVec3> =
        Vec::with_capacity(usize::try_from(estimate).unwrap_or(0).min(bytes.len() / 4 + 1));
    let mut classes_seen = [0u64; 256];
    let mut left_out = 0u64;
    let mut kept_index = 0u64;
    let start = raw.offset as usize;
    let mut decode = |chunk: &[u8], first: u64, vertices: &mut Vec<DVec3>| -> Result<(), ReadError> {
        for (k, rec) in chunk.chunks_exact(len).enumerate() {
            let class = rec[class_at] & class_mask;
            classes_seen[class as usize] += 1;
            if opts.classes == Classes::Ground && class != GROUND {
                left_out += 1;
                continue;
            }
            kept_index += 1;
            if !(kept_index - 1).is_multiple_of(every) {
                left_out += 1;
                continue;
            }
            let xi = i32::from_le_bytes([rec[0], rec[1], rec[2], rec[3]]);
            let yi = i32::from_le_bytes([rec[4], rec[5], rec[6], rec[7]]);
            let zi = i32::from_le_bytes([rec[8], rec[9], rec[10], rec[11]]);
            let p = DVec3::new(t.x.direct(xi), t.y.direct(yi), t.z.direct(zi));
            if !p.to_array().iter().all(|&v| crate::read::survey_sized(v)) {
                let index = first + k as u64;
                return Err(err(
                    name,
                    if raw.compressed { start } else { start + index as usize * len },
                    format!(
                        "point {} has a coordinate that is not a finite number of survey size (the \
                         header's scale or offset is NaN, infinite or huge): the file is damaged",
                        index + 1
                    ),
                ));
            }
            vertices.push(p);
        }
        Ok(())
    };
    if raw.compressed {
        let vlr = header.laz_vlr().map_err(|e| {
            err(name, 0, format!("the file is compressed (LAZ) but its LASzip VLR cannot be read ({e}): the file is damaged"))
        })?;
        check_chunk_table(name, bytes, start, n, vlr.chunk_size())?;
        let mut src = Cursor::new(bytes);
        src.set_position(start as u64);
        let mut dec = laz::LasZipDecompressor::new(src, vlr).map_err(|e| {
            err(
                name,
                start,
                format!("the LAZ point data cannot be opened ({e}): the file is damaged or truncated"),
            )
        })?;
        let mut buf = vec![0u8; BATCH.min(n as usize) * len];
        let mut done = 0u64;
        while done < n {
            let m = (n - done).min(BATCH as u64) as usize;
            let out = &mut buf[..m * len];
            dec.decompress_many(out).map_err(|e| {
                err(
                    name,
                    start,
                    format!(
                        "LAZ decompression failed within points {}..{} ({e}): the file is damaged or \
                         truncated",
                        done + 1,
                        done + m as u64
                    ),
                )
            })?;
            decode(out, done, &mut vertices)?;
            done += m as u64;
            progress.report(Stage::Read, done as f64 / n as f64);
        }
    } else {
        let data = &bytes[start..start + n as usize * len];
        let mut done = 0u64;
        for chunk in data.chunks(BATCH * len) {
            decode(chunk, done, &mut vertices)?;
            done += (chunk.len() / len) as u64;
            progress.report(Stage::Read, done as f64 / n.max(1) as f64);
        }
    }
    let mut warnings = Vec::new();
    if n == 0 {
        warnings.push(Warning::new(name, "the LAS file holds no points: no survey data"));
    } else if vertices.is_empty() {
        let ground = classes_seen[GROUND as usize];
        warnings.push(Warning::new(
            name,
            format!(
                "none of its {n} points was kept ({ground} ground points of class 2): the \
                 classification filter left nothing; read all classes (the `classes` setting)"
            ),
        ));
    }
    if let Some(max) = opts.max_points
        && vertices.len() as u64 > max
    {
        return Err(crate::read::too_many(name, vertices.len() as u64, max));
    }
    let counts = SurveyCounts { points: n as usize, left_out: left_out as usize, ..SurveyCounts::default() };
    let _ = raw.version;
    Ok(Survey { name: name.into(), vertices, triangles: Vec::new(), counts, warnings })
}

/// LAS version, point format and point count of a LAS/LAZ file, for a status line
/// (`LAS 1.2, point format 3, 1065 points`); `None` when the header is unreadable.
pub fn describe(bytes: &[u8]) -> Option<String> {
    let raw = check_header("", bytes).ok()?;
    Some(format!(
        "{} {}.{}, point format {}",
        if raw.compressed { "LAZ" } else { "LAS" },
        raw.version.0,
        raw.version.1,
        raw.format
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;
    use crate::progress::NoProgress;

    /// A LAS file of `pts` (x, y, z raw integers, class) in point format `format`,
    /// version 1.`minor`, with scale 0.01 and a UTM-like offset.
    pub(crate) fn las_file(minor: u8, format: u8, pts: &[([i32; 3], u8)]) -> Vec<u8> {
        let header_size: u16 = match minor {
            0..=2 => 227,
            3 => 235,
            _ => 375,
        };
        let record_len: u16 = [20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67][format as usize];
        let mut b = vec![0u8; header_size as usize];
        b[..4].copy_from_slice(b"LASF");
        b[24] = 1;
        b[25] = minor;
        b[94..96].copy_from_slice(&header_size.to_le_bytes());
        b[96..100].copy_from_slice(&u32::from(header_size).to_le_bytes());
        b[104] = format;
        b[105..107].copy_from_slice(&record_len.to_le_bytes());
        let n = pts.len() as u32;
        b[107..111].copy_from_slice(&if minor >= 4 { 0u32 } else { n }.to_le_bytes());
        for (i, v) in [0.01f64, 0.01, 0.01, 480_000.0, 6_770_000.0, 0.0].iter().enumerate() {
            b[131 + 8 * i..139 + 8 * i].copy_from_slice(&v.to_le_bytes());
        }
        if minor >= 4 {
            b[247..255].copy_from_slice(&u64::from(n).to_le_bytes());
        }
        for (p, class) in pts {
            let mut r = vec![0u8; record_len as usize];
            for k in 0..3 {
                r[4 * k..4 * k + 4].copy_from_slice(&p[k].to_le_bytes());
            }
            let (at, _) = class_field(format);
            r[at] = *class;
            if format >= 6 {
                r[14] = 0x11; // return 1 of 1
            } else {
                r[14] = 0x09;
            }
            b.extend_from_slice(&r);
        }
        b
    }

    fn opts() -> ReadOptions {
        ReadOptions::default()
    }

    #[test]
    fn every_version_and_point_format_reads_scaled_coordinates() {
        let pts = [([1, 2, 3], 2u8), ([-100, 250, 7], 1), ([123_456, -7, 0], 2)];
        for minor in 0..=4u8 {
            for format in 0..=10u8 {
                if (format >= 6 && minor < 4) || (format >= 4 && minor < 3) || (format >= 2 && minor < 2) {
                    continue;
                }
                let b = las_file(minor, format, &pts);
                let s = read("t.las", &b, &opts(), &mut NoProgress)
                    .unwrap_or_else(|e| panic!("1.{minor} PF{format}: {e}"));
                assert_eq!(s.vertices.len(), 3, "1.{minor} PF{format}");
                assert_eq!(s.vertices[0], DVec3::new(0.01 * 1.0 + 480_000.0, 0.01 * 2.0 + 6_770_000.0, 0.03));
                assert_eq!(s.vertices[2].x, 0.01 * 123_456.0 + 480_000.0);
                assert_eq!(s.counts.points, 3);
            }
        }
    }

    #[test]
    fn ground_filter_and_thinning() {
        let pts: Vec<([i32; 3], u8)> = (0..10).map(|i| ([i, i, i], if i % 2 == 0 { 2 } else { 5 })).collect();
        for format in [0u8, 6] {
            let b = las_file(4, format, &pts);
            let mut o = opts();
            o.classes = Classes::Ground;
            let s = read("t.las", &b, &o, &mut NoProgress).unwrap();
            assert_eq!(s.vertices.len(), 5);
            assert_eq!(s.counts.left_out, 5);
            o.thin = 2;
            let s = read("t.las", &b, &o, &mut NoProgress).unwrap();
            // Ground points 0, 2, 4, 6, 8; every 2nd of them: 0, 4, 8.
            let xs: Vec<f64> = s.vertices.iter().map(|v| ((v.x - 480_000.0) * 100.0).round()).collect();
            assert_eq!(xs, [0.0, 4.0, 8.0]);
            assert_eq!(s.counts.points, 10);
            assert_eq!(s.counts.left_out, 7);
        }
    }

    #[test]
    fn truncated_and_damaged_headers_say_where() {
        let b = las_file(2, 3, &[([1, 2, 3], 2), ([4, 5, 6], 2)]);
        let e = read("t.las", &b[..b.len() - 5], &opts(), &mut NoProgress).unwrap_err();
        assert!(e.message.contains("holds only 1 whole records") && e.message.contains("truncated"), "{e}");
        let e = read("t.las", &b[..100], &opts(), &mut NoProgress).unwrap_err();
        assert!(e.message.contains("inside the LAS header"), "{e}");
        let mut d = b.clone();
        d[107..111].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = read("t.las", &d, &opts(), &mut NoProgress).unwrap_err();
        assert!(e.message.contains("declares 4294967295 points"), "{e}");
        let e = read("t.las", b"PK\x03\x04 not las", &opts(), &mut NoProgress).unwrap_err();
        assert!(e.message.starts_with("at byte offset 0: expected a LAS file"), "{e}");
        assert!(!e.message.contains('\x03'), "{e}");
        let mut o = opts();
        o.max_points = Some(1);
        let e = read("t.las", &b, &o, &mut NoProgress).unwrap_err();
        assert!(e.message.contains("more than the 1 this conversion may hold"), "{e}");
    }
}
