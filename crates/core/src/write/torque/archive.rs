//! The package's README and its deterministic `.zip`.

use super::{PieceInfo, TorqueProfile, WORLD_UNIT};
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
