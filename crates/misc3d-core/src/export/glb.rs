//! Binary glTF 2.0 (`.glb`): one glTF mesh and node per mesh, under a root node that turns
//! misc3d's z-up into glTF's y-up (`(x, y, z) → (x, z, −y)`; the vertex data are unchanged).
//!
//! Colours are sRGB in misc3d and linear in glTF, so they are converted. A mesh with one
//! colour keeps its indexed vertices and gets a material whose `baseColorFactor` is that
//! colour; a mesh with per-face colours has its vertices split per face (three per triangle,
//! normals kept) with a per-vertex `COLOR_0`, so every triangle keeps its exact colour.
//! Materials with alpha < 1 use `alphaMode` `BLEND`; all are double-sided (misc3d shows both
//! sides). Empty meshes are left out. Point sets become `POINTS` primitives with a per-point
//! `COLOR_0`.

use std::io::{Result, Write};

use serde_json::{json, Value};

use super::{vertex_colored, ExportMesh, ExportPoints};
use crate::mesh::Vec3;

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// sRGB to linear, the glTF convention for colours.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_rgba(c: [f64; 4]) -> [f64; 4] {
    [
        srgb_to_linear(c[0]),
        srgb_to_linear(c[1]),
        srgb_to_linear(c[2]),
        c[3],
    ]
}

/// A unit normal (glTF requires unit length); degenerate ones become +z.
fn unit(n: Vec3) -> [f32; 3] {
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if l.is_finite() && l > 0.0 {
        [(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Pads `v` with `byte` to a multiple of 4 bytes (glTF's alignment).
fn pad4(v: &mut Vec<u8>, byte: u8) {
    let pad = (4 - v.len() % 4) % 4;
    v.resize(v.len() + pad, byte);
}

struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        pad4(&mut self.bin, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target
        }));
        self.views.len() - 1
    }

    fn floats<const N: usize>(&mut self, data: &[[f32; N]], with_bounds: bool) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.view(&bytes, ARRAY_BUFFER);
        let ty = match N {
            3 => "VEC3",
            _ => "VEC4",
        };
        let mut acc = json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len(), "type": ty
        });
        if with_bounds {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for p in data {
                for k in 0..N {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            acc["min"] = json!(lo.to_vec());
            acc["max"] = json!(hi.to_vec());
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, ELEMENT_ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view, "componentType": UNSIGNED_INT, "count": data.len(), "type": "SCALAR"
        }));
        self.accessors.len() - 1
    }
}

fn material(base: [f64; 4], translucent: bool, m: &ExportMesh<'_>, name: &str) -> Value {
    let exponent = m.material[3].max(0.0);
    let roughness = (2.0 / (exponent + 2.0)).sqrt().sqrt().clamp(0.0, 1.0);
    json!({
        "name": name,
        "pbrMetallicRoughness": {
            "baseColorFactor": base,
            "metallicFactor": 0.0,
            "roughnessFactor": roughness,
        },
        "alphaMode": if translucent { "BLEND" } else { "OPAQUE" },
        "doubleSided": true,
    })
}

/// The glTF JSON document and its binary buffer.
pub(crate) fn build(meshes: &[ExportMesh<'_>], points: &[ExportPoints<'_>]) -> (Value, Vec<u8>) {
    let mut b = Builder {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let (mut gmeshes, mut materials, mut nodes) = (Vec::new(), Vec::new(), Vec::new());
    let f32s = |v: Vec3| v.map(|x| x as f32);
    for (s, m) in meshes.iter().enumerate() {
        if m.faces.is_empty() {
            continue;
        }
        let translucent = (0..m.faces.len()).any(|f| m.color(f)[3] < 1.0);
        let mut attributes = serde_json::Map::new();
        let (indices, mat) = if m.is_uniform() {
            let pos: Vec<[f32; 3]> = m.vertices.iter().map(|&v| f32s(v)).collect();
            let nrm: Vec<[f32; 3]> = m.normals.iter().map(|&n| unit(n)).collect();
            attributes.insert("POSITION".into(), json!(b.floats(&pos, true)));
            attributes.insert("NORMAL".into(), json!(b.floats(&nrm, false)));
            let idx: Vec<u32> = m.faces.iter().flatten().copied().collect();
            let base = linear_rgba(m.color(0));
            (idx, material(base, translucent, m, &format!("mesh{s}")))
        } else {
            let vc = vertex_colored(m);
            let pos: Vec<[f32; 3]> = vc.vertices.iter().map(|&v| f32s(v)).collect();
            let nrm: Vec<[f32; 3]> = vc.normals.iter().map(|&n| unit(n)).collect();
            let col: Vec<[f32; 4]> = vc
                .colors
                .iter()
                .map(|&c| linear_rgba(c).map(|x| x as f32))
                .collect();
            attributes.insert("POSITION".into(), json!(b.floats(&pos, true)));
            attributes.insert("NORMAL".into(), json!(b.floats(&nrm, false)));
            attributes.insert("COLOR_0".into(), json!(b.floats(&col, false)));
            let idx: Vec<u32> = vc.faces.iter().flatten().copied().collect();
            (idx, material([1.0; 4], translucent, m, &format!("mesh{s}")))
        };
        let ind = b.indices(&indices);
        materials.push(mat);
        gmeshes.push(json!({
            "name": format!("mesh{s}"),
            "primitives": [{
                "attributes": attributes, "indices": ind, "material": materials.len() - 1, "mode": 4
            }],
        }));
        nodes.push(json!({"name": format!("mesh{s}"), "mesh": gmeshes.len() - 1}));
    }
    for (k, p) in points.iter().enumerate() {
        if p.positions.is_empty() {
            continue;
        }
        let pos: Vec<[f32; 3]> = p.positions.iter().map(|&v| f32s(v)).collect();
        let col: Vec<[f32; 4]> = (0..pos.len())
            .map(|i| linear_rgba(p.color(i)).map(|x| x as f32))
            .collect();
        let translucent = (0..pos.len()).any(|i| p.color(i)[3] < 1.0);
        let mut attributes = serde_json::Map::new();
        attributes.insert("POSITION".into(), json!(b.floats(&pos, true)));
        attributes.insert("COLOR_0".into(), json!(b.floats(&col, false)));
        materials.push(json!({
            "name": format!("points{k}"),
            "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0},
            "alphaMode": if translucent { "BLEND" } else { "OPAQUE" },
        }));
        gmeshes.push(json!({
            "name": format!("points{k}"),
            "primitives": [{"attributes": attributes, "material": materials.len() - 1, "mode": 0}],
        }));
        nodes.push(json!({"name": format!("points{k}"), "mesh": gmeshes.len() - 1}));
    }
    let children: Vec<usize> = (1..=nodes.len()).collect();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let mut all_nodes = vec![json!({
        "name": "misc3d_scene", "rotation": [-h, 0.0, 0.0, h], "children": children
    })];
    all_nodes.extend(nodes);
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "misc3d export_scene"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": all_nodes,
    });
    if !gmeshes.is_empty() {
        pad4(&mut b.bin, 0);
        doc["meshes"] = json!(gmeshes);
        doc["materials"] = json!(materials);
        doc["accessors"] = json!(b.accessors);
        doc["bufferViews"] = json!(b.views);
        doc["buffers"] = json!([{"byteLength": b.bin.len()}]);
    }
    (doc, b.bin)
}

pub(crate) fn write<W: Write>(
    w: &mut W,
    meshes: &[ExportMesh<'_>],
    points: &[ExportPoints<'_>],
) -> Result<()> {
    let (doc, bin) = build(meshes, points);
    let mut js = serde_json::to_vec(&doc)?;
    pad4(&mut js, b' ');
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + js.len() + bin_chunk;
    let total =
        u32::try_from(total).map_err(|_| std::io::Error::other("scene too large for GLB"))?;
    w.write_all(b"glTF")?;
    w.write_all(&2u32.to_le_bytes())?;
    w.write_all(&total.to_le_bytes())?;
    w.write_all(&(js.len() as u32).to_le_bytes())?;
    w.write_all(b"JSON")?;
    w.write_all(&js)?;
    if !bin.is_empty() {
        w.write_all(&(bin.len() as u32).to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        w.write_all(&bin)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn uniform_mesh_is_indexed_and_per_face_mesh_split() {
        let s = scene();
        let (doc, bin) = build(&s.meshes(), &[]);
        let acc = doc["accessors"].as_array().unwrap();
        // mesh 0 (per-face): POSITION, NORMAL, COLOR_0 with 12 corners; mesh 1: 3 vertices.
        assert_eq!(acc[0]["count"], 12);
        assert_eq!(acc[2]["type"], "VEC4");
        assert_eq!(acc[4]["count"], 3);
        assert_eq!(doc["materials"][0]["alphaMode"], "BLEND");
        assert_eq!(doc["materials"][1]["alphaMode"], "OPAQUE");
        let base = &doc["materials"][1]["pbrMetallicRoughness"]["baseColorFactor"];
        assert!((base[0].as_f64().unwrap() - srgb_to_linear(0.2)).abs() < 1e-12);
        assert_eq!(doc["buffers"][0]["byteLength"], bin.len());
        assert_eq!(bin.len() % 4, 0);
    }

    #[test]
    fn glb_header_and_chunks() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes(), &[]).unwrap();
        assert_eq!(&out[0..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes(out[8..12].try_into().unwrap()) as usize,
            out.len()
        );
        let jl = u32::from_le_bytes(out[12..16].try_into().unwrap()) as usize;
        assert_eq!(&out[16..20], b"JSON");
        assert_eq!(&out[20 + jl + 4..20 + jl + 8], b"BIN\0");
        let doc: Value = serde_json::from_slice(&out[20..20 + jl]).unwrap();
        assert_eq!(doc["asset"]["version"], "2.0");
    }

    #[test]
    fn points_are_a_points_primitive() {
        let pos = [[0.0, 1.0, 2.0], [1.0, 1.0, 1.0]];
        let col = [[1.0, 0.0, 0.0, 0.5]];
        let pts = [ExportPoints {
            positions: &pos,
            colors: &col,
        }];
        let (doc, _) = build(&[], &pts);
        assert_eq!(doc["meshes"][0]["primitives"][0]["mode"], 0);
        assert_eq!(doc["materials"][0]["alphaMode"], "BLEND");
        assert_eq!(doc["accessors"][1]["count"], 2);
    }

    #[test]
    fn srgb_conversion_endpoints() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-15);
        assert!((srgb_to_linear(0.5) - 0.214_041_140_482_232_55).abs() < 1e-12);
    }
}
