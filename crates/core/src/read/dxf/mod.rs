//! AutoCAD DXF, ASCII and binary, read by a group-code reader of our own.
//!
//! Read: POINT, LINE, 3DFACE, POLYLINE (3D polyline, polygon mesh, polyface mesh, 2D
//! polyline in its OCS), LWPOLYLINE, MESH (level 0), and INSERT expanded recursively
//! (block base point, scale, rotation, OCS, MINSERT arrays; nesting up to 32 blocks
//! deep, self-reference cycles skipped with a warning, an expansion past 10^6 block
//! instances or 2 x 10^7 vertices refused with an error before it starts). Entities
//! of the ENTITIES section (and records found outside any section) are model space;
//! blocks contribute only through INSERT; paper space (group 67 = 1) is skipped.
//! Everything else (curves, text, solids, dimensions ...) is counted in
//! `counts.skipped` and named in one grouped warning.
//!
//! A 2D POLYLINE's z is its elevation (group 30 of the POLYLINE), except where a
//! vertex carries a non-zero z of its own: many writers (Kirra's contours among them)
//! leave the elevation 0 and put each contour's height on its vertices, and AutoCAD's
//! rule would flatten those to z = 0. A conflict between the two is warned.
//!
//! Vertices: POINT and LINE end points and polyline vertices are kept as they are
//! (`counts.points`, `counts.segments`); 3DFACE corners that are exactly equal are
//! merged so the faces form an indexed mesh; MESH and POLYLINE meshes keep their own
//! vertices. Triangles with zero area are dropped with a warning. A mirrored INSERT
//! (negative determinant) reverses the triangles' order so their normals keep the
//! side the block gave them.

mod curves;
mod emit;
mod entity;
mod mesh;
mod notes;
mod ocs;
mod polyline;
mod simple;
mod tags;

use std::collections::HashMap;

use super::{ReadError, ReadOptions};
use crate::progress::{NoProgress, Progress};
use crate::survey::{Survey, Warning};
use emit::Blocks;
use entity::{Ent, Geom, Parser, Stop};
use notes::Notes;

/// Read a DXF file (ASCII or binary).
///
/// # Errors
/// [`ReadError`] with the line (byte offset + 1 for binary files), the entity type and
/// handle, what is wrong and what to do: a group code that is not an integer, a value
/// missing at the end, a coordinate that is not a finite number, a damaged binary
/// sentinel, or an INSERT expansion too large to be real.
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    read_with(name, bytes, &ReadOptions::default(), &mut NoProgress)
}

/// [`read`] with options (the chord tolerance for curves) and progress.
///
/// # Errors
/// As [`read`].
pub fn read_with(
    name: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<Survey, ReadError> {
    if bytes.trim_ascii().is_empty() {
        return Err(ReadError {
            file: name.into(),
            line: None,
            entity: None,
            message: format!("the file is empty ({} bytes): expected a DXF drawing", bytes.len()),
        });
    }
    if let Some(c) = opts.chord
        && !(c.is_finite() && c > 0.0)
    {
        return Err(ReadError {
            file: name.into(),
            line: None,
            entity: None,
            message: format!("chord tolerance {c}: it must be a length greater than 0 (file units)"),
        });
    }
    let mut p = Parser::new(name, bytes)?;
    p.chord = opts.chord;
    let binary = tags::is_binary(bytes);
    // Model space is emitted as it is parsed (memory: the result, not the file's
    // entities); INSERTs met before any BLOCKS section wait for the blocks.
    let mut e = emit::Emitter::new(name, binary, Notes::default());
    let mut deferred: Vec<Ent<'_>> = Vec::new();
    let mut blocks: Blocks<'_> = HashMap::new();
    let mut blocks_seen = false;
    let mut any_entity = false;
    let mut eof = false;
    let mut sections = 0usize;
    let mut outside = false;
    while let Some(head) = p.next_record()? {
        if head.is("EOF") {
            eof = true;
            break;
        }
        if head.is("ENDSEC") {
            continue;
        }
        if head.is("SECTION") {
            sections += 1;
            let section = p.buf.iter().find(|t| t.code == 2).map(|t| t.text().to_ascii_uppercase());
            let end = match section.as_deref() {
                Some(b"ENTITIES") => p.entities(
                    &mut |ent| {
                        any_entity = true;
                        accept(&mut e, &blocks, &mut deferred, blocks_seen, ent)
                    },
                    false,
                    progress,
                )?,
                Some(b"BLOCKS") => {
                    blocks_seen = true;
                    read_blocks(&mut p, &mut blocks, progress)?
                }
                _ => p.skip_section(progress)?,
            };
            match end {
                Stop::Eof => {
                    eof = true;
                    break;
                }
                Stop::Bytes => {
                    let what = match &section {
                        Some(s) => format!("its {} section", crate::read::shown(s)),
                        None => "a SECTION".to_string(),
                    };
                    return Err(p.truncated(&what));
                }
                _ => {}
            }
            continue;
        }
        // A record outside any section: some writers emit bare entities.
        outside = true;
        if let Some(ent) = p.entity(head)? {
            any_entity = true;
            accept(&mut e, &blocks, &mut deferred, blocks_seen, ent)?;
        }
    }
    if sections == 0 && !any_entity {
        return Err(ReadError {
            file: name.into(),
            line: None,
            entity: None,
            message: "no DXF sections or entities were found: the file is not a DXF drawing".into(),
        });
    }
    if outside {
        p.notes
            .add("outside", || (None, None, "entities outside any SECTION were read as model space".into()));
    }
    e.emit(&blocks, &deferred, None, false, 0)?;
    let mut extra: Vec<Warning> = Vec::new();
    if !eof {
        extra.push(Warning::new(
            name,
            "the file ends without its end marker (no '0 EOF' record) after its last section: it may \
             be truncated; export it again if anything is missing",
        ));
    }
    let mut notes = std::mem::take(&mut p.notes);
    notes.absorb(e.notes);
    let mut survey = e.survey;
    survey.warnings = notes.finish(name);
    survey.warnings.extend(extra);
    if survey.vertices.is_empty() {
        survey.warnings.push(Warning::new(
            name,
            "no points, lines, polylines, curves or faces were found: the file gives no survey data",
        ));
    }
    Ok(survey)
}

/// A model-space entity: emitted now, or kept for the end when it is an INSERT and the
/// blocks are not read yet.
fn accept<'a>(
    e: &mut emit::Emitter<'a>,
    blocks: &Blocks<'a>,
    deferred: &mut Vec<Ent<'a>>,
    blocks_seen: bool,
    ent: Ent<'a>,
) -> Result<(), ReadError> {
    if !blocks_seen && matches!(ent.geom, Geom::Insert(_)) {
        deferred.push(ent);
        Ok(())
    } else {
        e.emit(blocks, std::slice::from_ref(&ent), None, false, 0)
    }
}

/// The BLOCKS section: BLOCK ... ENDBLK definitions.
fn read_blocks<'a>(
    p: &mut Parser<'a>,
    blocks: &mut Blocks<'a>,
    progress: &mut dyn Progress,
) -> Result<Stop<'a>, ReadError> {
    let mut next = p.next_record()?;
    loop {
        let Some(head) = next else {
            return Ok(Stop::Bytes);
        };
        if head.is("ENDSEC") {
            return Ok(Stop::EndSec);
        }
        if head.is("EOF") {
            return Ok(Stop::Eof);
        }
        if !head.is("BLOCK") {
            // ENDBLK without BLOCK, or an entity between blocks: nothing to instance.
            next = p.next_record()?;
            continue;
        }
        let mut block = p.block_head(head)?;
        let mut ents = Vec::new();
        let end = p.entities(
            &mut |ent| {
                ents.push(ent);
                Ok(())
            },
            true,
            progress,
        )?;
        block.ents = ents;
        let key = block.name.to_ascii_uppercase();
        if let Some(old) = blocks.get(&key) {
            let (pos, name, first) = (block.pos, crate::read::shown(block.name), old.pos);
            p.notes.add("dup-block", || {
                (
                    Some(pos),
                    Some(format!("BLOCK {name}")),
                    format!(
                        "block '{name}' is defined twice (first at {first}): the first definition was kept"
                    ),
                )
            });
        } else {
            blocks.insert(key, block);
        }
        next = match end {
            Stop::EndBlk => p.next_record()?,
            Stop::Block(h) => {
                let pos = h.pos;
                p.notes.add("endblk", || {
                    (Some(pos), None, "a BLOCK starts before the previous one ended (missing ENDBLK)".into())
                });
                Some(h)
            }
            other => return Ok(other),
        };
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests;
