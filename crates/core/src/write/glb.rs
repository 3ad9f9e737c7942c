//! Binary glTF 2.0 (`.glb`) of a triangle mesh, for viewers and engines that read glTF
//! (Blender, three.js, Godot, Unity's importers): one mesh, f32 positions relative to
//! the survey origin (which `asset.extras.origin` keeps in full), u32 indices, and a
//! node rotation that turns the survey's z-up into glTF's y-up.

use crate::geom::DVec3;

const MAGIC: u32 = 0x4654_6C67; // "glTF"
const JSON: u32 = 0x4E4F_534A; // "JSON"
const BIN: u32 = 0x004E_4942; // "BIN\0"
/// glTF's `componentType` of f32 and u32, and its buffer targets.
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// A `.glb` of `vertices` (relative to `origin`) and `triangles`. With no triangles the
/// file holds an empty scene (glTF has no empty accessor).
pub fn write_mesh(vertices: &[DVec3], triangles: &[[u32; 3]], origin: DVec3, comment: &str) -> Vec<u8> {
    let mut bin = Vec::with_capacity(vertices.len() * 12 + triangles.len() * 12);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let drawn = !triangles.is_empty() && !vertices.is_empty();
    if drawn {
        for v in vertices {
            let p = [v.x as f32, v.y as f32, v.z as f32];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
                bin.extend_from_slice(&p[k].to_le_bytes());
            }
        }
        for i in triangles.iter().flatten() {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let positions = vertices.len() * 12;
    let list = |v: [f32; 3]| format!("[{},{},{}]", v[0], v[1], v[2]);
    let asset = format!(
        r#""asset":{{"version":"2.0","generator":"quarry","extras":{{"origin":[{},{},{}],"comment":{}}}}}"#,
        origin.x,
        origin.y,
        origin.z,
        json_string(comment)
    );
    let json = if drawn {
        format!(
            concat!(
                "{{{asset},\"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],",
                "\"nodes\":[{{\"mesh\":0,\"rotation\":[-0.70710678,0,0,0.70710678]}}],",
                "\"meshes\":[{{\"primitives\":[{{\"attributes\":{{\"POSITION\":0}},\"indices\":1,\"mode\":4}}]}}],",
                "\"buffers\":[{{\"byteLength\":{total}}}],",
                "\"bufferViews\":[{{\"buffer\":0,\"byteOffset\":0,\"byteLength\":{positions},\"target\":{ab}}},",
                "{{\"buffer\":0,\"byteOffset\":{positions},\"byteLength\":{indices},\"target\":{eab}}}],",
                "\"accessors\":[{{\"bufferView\":0,\"componentType\":{float},\"count\":{vertices},\"type\":\"VEC3\",\"min\":{lo},\"max\":{hi}}},",
                "{{\"bufferView\":1,\"componentType\":{uint},\"count\":{count},\"type\":\"SCALAR\"}}]}}"
            ),
            asset = asset,
            total = bin.len(),
            positions = positions,
            indices = bin.len() - positions,
            ab = ARRAY_BUFFER,
            eab = ELEMENT_ARRAY_BUFFER,
            float = FLOAT,
            vertices = vertices.len(),
            lo = list(lo),
            hi = list(hi),
            uint = UNSIGNED_INT,
            count = triangles.len() * 3,
        )
    } else {
        format!("{{{asset},\"scene\":0,\"scenes\":[{{\"nodes\":[]}}]}}")
    };
    let mut json = json.into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    // Positions and indices are 4-byte values: the binary chunk is already aligned.
    let total = 12 + 8 + json.len() + if drawn { 8 + bin.len() } else { 0 };
    let mut out = Vec::with_capacity(total);
    for word in [MAGIC, 2, total as u32, json.len() as u32, JSON] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(&json);
    if drawn {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&BIN.to_le_bytes());
        out.extend_from_slice(&bin);
    }
    out
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if u32::from(c) < 0x20 => out.push_str(&format!("\\u{:04x}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    }

    #[test]
    fn a_triangle_reads_back_from_its_chunks() {
        let v = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(2.5, 0.0, 1.0), DVec3::new(0.0, -3.0, 1.0)];
        let glb =
            write_mesh(&v, &[[0, 1, 2]], DVec3::new(477_971.068_435_67, 6_771_620.5, 226.0), "pit \"A\"\\\n");
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!((u32_at(&glb, 4), u32_at(&glb, 8) as usize), (2, glb.len()));
        let json_len = u32_at(&glb, 12) as usize;
        assert_eq!(u32_at(&glb, 16), JSON);
        assert_eq!(json_len % 4, 0);
        let doc: serde_json::Value =
            serde_json::from_slice(&glb[20..20 + json_len]).expect("JSON chunk parses");
        assert_eq!(doc["asset"]["version"], "2.0");
        assert_eq!(
            doc["asset"]["extras"]["origin"][0].as_f64(),
            Some(477_971.068_435_67),
            "the origin in full"
        );
        assert_eq!(doc["asset"]["extras"]["comment"], "pit \"A\"\\\n");
        let pos = &doc["accessors"][0];
        assert_eq!((pos["count"].as_u64(), pos["type"].as_str()), (Some(3), Some("VEC3")));
        let floats = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array().map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect()).unwrap_or_default()
        };
        assert_eq!(floats(&pos["min"]), [0.0, -3.0, 0.0]);
        assert_eq!(floats(&pos["max"]), [2.5, 0.0, 1.0]);
        assert_eq!(doc["accessors"][1]["count"].as_u64(), Some(3));
        let bin = 20 + json_len;
        assert_eq!(u32_at(&glb, bin + 4), BIN);
        let data = &glb[bin + 8..];
        assert_eq!(data.len(), u32_at(&glb, bin) as usize);
        assert_eq!(data.len() as u64, doc["buffers"][0]["byteLength"].as_u64().unwrap_or(0));
        let f =
            |k: usize| f32::from_le_bytes([data[k * 4], data[k * 4 + 1], data[k * 4 + 2], data[k * 4 + 3]]);
        assert_eq!([f(3), f(4), f(5)], [2.5, 0.0, 1.0], "the second vertex");
        assert_eq!([u32_at(data, 36), u32_at(data, 40), u32_at(data, 44)], [0, 1, 2], "the triangle");
        // Nothing to draw: an empty scene, still a valid file.
        let empty = write_mesh(&[], &[], DVec3::ZERO, "");
        assert_eq!(u32_at(&empty, 8) as usize, empty.len());
        let doc: serde_json::Value = serde_json::from_slice(&empty[20..]).expect("parses");
        assert_eq!(doc["scenes"][0]["nodes"], serde_json::json!([]));
    }
}
