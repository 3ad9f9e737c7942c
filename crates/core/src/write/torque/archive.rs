//! The package's README and its deterministic `.zip`.

use super::{PieceInfo, TorqueProfile, WORLD_UNIT};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use zip::write::{PreparedZipFile, SimpleFileOptions};

/// How the pieces are stored in the zip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// Stored as they are: the fastest to write (the pieces are as large as the
    /// Quake III `.map`).
    #[default]
    Stored,
    /// Deflate at its fastest level: about a sixth of the size, several times the time.
    Deflate,
}

/// The README: what is in the package and how to build and place it.
pub fn readme(
    name: &str,
    texture: &str,
    profile: TorqueProfile,
    pieces: &[PieceInfo],
    skipped: usize,
) -> String {
    let mut s = String::with_capacity(2048 + pieces.len() * 32);
    let dialect = match profile {
        TorqueProfile::Float => "coordinates with 4 decimals (map2dif of TGE 1.5)",
        TorqueProfile::Integer => "whole-number coordinates within +-4096 (early Torque)",
    };
    let _ = write!(
        s,
        "Quarry level \"{name}\" for the Torque Game Engine\r\n\
         ==============================================\r\n\r\n\
         {name}.mis                 the mission (copy it to <game>/data/missions/)\r\n\
         interiors/{name}/          the interior pieces as Valve 220 .map files ({n}), {dialect}\r\n\r\n\
         Build every piece with map2dif (it reads Valve 220 maps):\r\n\r\n\
         \x20   cd interiors/{name}\r\n",
        n = pieces.len(),
    );
    for p in pieces {
        let _ = write!(s, "    map2dif {}.map\r\n", p.base);
    }
    let _ = write!(
        s,
        "\r\nthen put the .dif files in the folder the mission names, <game>/data/interiors/{name}/\r\n\
         (the mission loads ~/data/interiors/{name}/<piece>.dif).\r\n\
         The surveyed surface is textured \"{texture}\" and every other face NULL: put a\r\n\
         24- or 32-bit {texture}.png or {texture}.jpg beside the .map files (map2dif stops\r\n\
         when a texture is missing).\r\n\r\n\
         Every brush is in one \"detail\" entity: there are no zones and no portals, every\r\n\
         face is in the outside zone and is drawn, in an open pit or inside a closed cave.\r\n\r\n\
         Units: {gs} map units of the Quake III level are one Torque world unit (a metre at\r\n\
         Quarry's default scale). A piece holds the level at {r} file units a map unit\r\n\
         around its own origin, with geometry_scale {g}; its InteriorInstance stands at\r\n\
         origin / {gs}, so the pieces meet as the Quake III level's brushes do.\r\n",
        gs = WORLD_UNIT,
        r = pieces.first().map_or(1.0, |p| p.resolution[0]),
        g = pieces.first().map_or(WORLD_UNIT, |p| p.geometry_scale),
    );
    if skipped > 0 {
        let _ = write!(
            s,
            "\r\n{skipped} brushes were left out: map2dif would not build them as written\r\n\
             (see the conversion's warnings).\r\n"
        );
    }
    s
}

/// Options of every zip entry: 1980-01-01 00:00, `rw-r--r--`, made by Unix (whatever
/// the host), so the archive's bytes are the same everywhere.
pub fn entry_options(compression: Compression) -> SimpleFileOptions {
    let o = SimpleFileOptions::DEFAULT
        .last_modified_time(zip::DateTime::DEFAULT)
        .unix_permissions(0o644)
        .system(zip::System::Unix);
    match compression {
        // Level 1: the text compresses to about a sixth in a fraction of level 6's time.
        Compression::Deflate => {
            o.compression_method(zip::CompressionMethod::Deflated).compression_level(Some(1))
        }
        Compression::Stored => o.compression_method(zip::CompressionMethod::Stored),
    }
}

/// A piece's zip entry, made on its own (in parallel with the others).
pub fn prepare(path: &str, text: &[u8], compression: Compression) -> zip::result::ZipResult<PreparedZipFile> {
    let large = text.len() as u64 >= u64::from(u32::MAX);
    PreparedZipFile::from_data(path, entry_options(compression).large_file(large), text)
}

/// A piece as the zip gets it.
pub enum Entry<'a> {
    /// Compressed beforehand (in parallel): copied in as it is.
    Prepared(PreparedZipFile),
    /// Stored: its path and text, copied once into the archive (its CRC is computed as
    /// it is copied; a prepared entry would copy it three times more).
    Stored(&'a str, &'a [u8]),
}

/// The zip: the mission, the pieces in order, the README (`capacity`: the bytes
/// expected).
pub fn build_zip(
    name: &str,
    mission: &str,
    readme: &str,
    pieces: Vec<Entry<'_>>,
    compression: Compression,
    capacity: usize,
) -> zip::result::ZipResult<Vec<u8>> {
    let options = entry_options(compression);
    // Room for the whole archive at once: growing a buffer of 100 MB copies it over
    // and over.
    let mut zw = zip::ZipWriter::new(std::io::Cursor::new(Vec::with_capacity(capacity)));
    zw.start_file(format!("{name}.mis"), options)?;
    zw.write_all(mission.as_bytes())?;
    for piece in pieces {
        match piece {
            Entry::Prepared(p) => zw.add_prepared_file(p)?,
            Entry::Stored(path, text) => {
                let large = text.len() as u64 >= u64::from(u32::MAX);
                zw.start_file(path, options.large_file(large))?;
                zw.write_all(text)?;
            }
        }
    }
    zw.start_file("README.txt", options)?;
    zw.write_all(readme.as_bytes())?;
    Ok(zw.finish()?.into_inner())
}

/// Bytes of a local file header before the name.
const LOCAL: usize = 30;
/// Bytes of a central directory header before the name.
const CENTRAL: usize = 46;
/// Bytes of the end of central directory record.
const END: usize = 22;

/// The zip of `entries` (path, length), every one stored, in order: the same bytes as
/// [`build_zip`] with [`Compression::Stored`] (the zip crate's `ZipWriter` and
/// [`entry_options`]: version 1.0, made by Unix, 1980-01-01 00:00, `rw-r--r--`, no
/// extra fields), but laid out first and filled in parallel: `fill(i, out)` writes entry
/// `i`'s bytes into `out` (its length), straight into the archive, and the same task
/// computes its CRC and header. The offsets depend only on the entries' lengths, so
/// the bytes do not depend on the threads. `None` when the archive would need zip64
/// (an entry or the archive of 4 GiB or more, 65,535 entries or more) or a name is not
/// ASCII: [`build_zip`] writes those.
pub fn stored_zip(entries: &[(&str, usize)], fill: impl Fn(usize, &mut [u8]) + Sync) -> Option<Vec<u8>> {
    let limit = u32::MAX as usize;
    let ok = entries.len() < usize::from(u16::MAX)
        && entries.iter().all(|&(name, len)| name.is_ascii() && name.len() < 0xffff && len < limit);
    if !ok {
        return None;
    }
    let body: usize = entries.iter().map(|(name, len)| LOCAL + name.len() + len).sum();
    let directory: usize = entries.iter().map(|(name, _)| CENTRAL + name.len()).sum();
    if body + directory + END >= limit {
        return None;
    }
    // Zeroed pages from the system (no pass over them here): each task's first writes
    // fault its own part in.
    let mut out = vec![0u8; body + directory + END];
    let (mut rest, tail) = out.split_at_mut(body);
    let mut parts = Vec::with_capacity(entries.len());
    for (name, len) in entries {
        let (part, after) = rest.split_at_mut(LOCAL + name.len() + len);
        parts.push(part);
        rest = after;
    }
    let crcs: Vec<u32> = parts
        .into_par_iter()
        .enumerate()
        .map(|(i, part)| {
            let (name, len) = entries[i];
            let (head, data) = part.split_at_mut(LOCAL + name.len());
            fill(i, data);
            let crc = crc32fast::hash(data);
            head[..LOCAL].copy_from_slice(&header(0x0403_4b50, crc, len, name.len(), None)[..LOCAL]);
            head[LOCAL..].copy_from_slice(name.as_bytes());
            crc
        })
        .collect();
    let mut at = 0;
    let mut offset = 0;
    for (&(name, len), crc) in entries.iter().zip(crcs) {
        tail[at..at + CENTRAL].copy_from_slice(&header(0x0201_4b50, crc, len, name.len(), Some(offset)));
        tail[at + CENTRAL..at + CENTRAL + name.len()].copy_from_slice(name.as_bytes());
        at += CENTRAL + name.len();
        offset += LOCAL + name.len() + len;
    }
    let count = entries.len() as u16;
    let end = &mut tail[at..];
    end[..4].copy_from_slice(&0x0605_4b50u32.to_le_bytes());
    // Disk numbers 0, then the entries on this disk and in all, the directory's size and
    // offset, no comment.
    end[8..10].copy_from_slice(&count.to_le_bytes());
    end[10..12].copy_from_slice(&count.to_le_bytes());
    end[12..16].copy_from_slice(&(directory as u32).to_le_bytes());
    end[16..20].copy_from_slice(&(body as u32).to_le_bytes());
    Some(out)
}

/// A stored entry's local header (`offset: None`, 30 bytes) or central directory header
/// (`Some(offset of its local header)`, 46 bytes), without the name. Sizes are below
/// 4 GiB ([`stored_zip`] checks).
fn header(signature: u32, crc: u32, size: usize, name: usize, offset: Option<usize>) -> [u8; CENTRAL] {
    let mut h = [0u8; CENTRAL];
    h[..4].copy_from_slice(&signature.to_le_bytes());
    let mut at = 4;
    let mut put = |bytes: &[u8]| {
        h[at..at + bytes.len()].copy_from_slice(bytes);
        at += bytes.len();
    };
    if offset.is_some() {
        // Made by: Unix (3), zip 1.0.
        put(&0x030au16.to_le_bytes());
    }
    // Version needed 1.0, no flags, stored, 00:00 on 1980-01-01 (date 0x21), CRC, sizes,
    // name length, no extra field.
    put(&10u16.to_le_bytes());
    put(&0u16.to_le_bytes());
    put(&0u16.to_le_bytes());
    put(&0u16.to_le_bytes());
    put(&0x21u16.to_le_bytes());
    put(&crc.to_le_bytes());
    put(&(size as u32).to_le_bytes());
    put(&(size as u32).to_le_bytes());
    put(&(name as u16).to_le_bytes());
    put(&0u16.to_le_bytes());
    if let Some(offset) = offset {
        // No comment, disk 0, no internal attributes; external: a regular file,
        // rw-r--r-- (0o100644), in the upper half; the local header's offset.
        put(&0u16.to_le_bytes());
        put(&0u16.to_le_bytes());
        put(&0u16.to_le_bytes());
        put(&(0o100_644u32 << 16).to_le_bytes());
        put(&(offset as u32).to_le_bytes());
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parallel_stored_zip_is_the_zip_crates_bytes() {
        let texts: Vec<Vec<u8>> =
            (0..40).map(|i| (0..i * 997).map(|j| b"( 1.5 -2 0.0625 )\n"[j % 18]).collect()).collect();
        let names: Vec<String> = (0..texts.len()).map(|i| format!("interiors/pit/pit_{i:02}.map")).collect();
        let mut entries: Vec<(&str, &[u8])> = vec![("pit.mis", b"new SimGroup(MissionGroup) {\n};\n")];
        entries.extend(names.iter().zip(&texts).map(|(n, t)| (n.as_str(), t.as_slice())));
        entries.push(("README.txt", b"Quarry level\r\n"));
        let lens: Vec<(&str, usize)> = entries.iter().map(|&(n, t)| (n, t.len())).collect();
        let fill = |i: usize, out: &mut [u8]| out.copy_from_slice(entries[i].1);
        let ours = stored_zip(&lens, fill).expect("no zip64");
        let pieces = entries[1..entries.len() - 1].iter().map(|&(n, t)| Entry::Stored(n, t)).collect();
        let theirs = build_zip(
            "pit",
            "new SimGroup(MissionGroup) {\n};\n",
            "Quarry level\r\n",
            pieces,
            Compression::Stored,
            0,
        )
        .expect("zip");
        assert_eq!(ours.len(), theirs.len());
        assert!(ours == theirs, "the same bytes as the zip crate's");
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
        assert!(pool.install(|| stored_zip(&lens, fill)) == Some(ours), "the same at 3 threads");
        // A name that is not ASCII goes to the zip crate (its UTF-8 flag).
        assert_eq!(stored_zip(&[("pièce.map", 1)], |_, out| out[0] = b'x'), None);
    }
}
