//! Mesh files the package exports: PLY (ply-rs), OBJ + MTL (tobj), glTF binary (gltf) and a
//! small reader for OFF. Per-vertex colours become per-triangle colours (their mean).

use crate::scene::{Mesh, Scene};
use std::path::Path;

/// Loads a mesh file by its suffix.
pub fn load_mesh(path: &Path) -> Result<Scene, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let parse = || match ext.as_str() {
        "ply" => load_ply(path),
        "obj" => load_obj(path),
        "glb" | "gltf" => load_gltf(path),
        "off" => load_off(path),
        _ => Err(format!(
            "unsupported file type {ext:?} (expected .npy, .ply, .off, .obj or .glb)"
        )),
    };
    // The third-party parsers (ply-rs, tobj, gltf) panic on some hostile files (overflowing
    // counts in headers, found by the fuzz targets in fuzz/): such a file is refused like any
    // other malformed one. The panic's own message is silenced while a file is parsed.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(parse))
        .unwrap_or_else(|_| Err("malformed file (its parser gave up on it)".to_string()));
    std::panic::set_hook(hook);
    let scene = r.map_err(|e| format!("{}: {}", path.display(), one_line(&e)))?;
    for m in &scene.meshes {
        m.validate()
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(scene)
}

const GREY: [f32; 4] = [0.8, 0.8, 0.8, 1.0];

fn face_colors(faces: &[[u32; 3]], vcol: &[[f32; 4]]) -> Vec<[f32; 4]> {
    faces
        .iter()
        .map(|f| {
            let mut s = [0f32; 4];
            for &i in f {
                for k in 0..4 {
                    s[k] += vcol[i as usize][k] / 3.0;
                }
            }
            s
        })
        .collect()
}

/// Fan-triangulates a polygon.
fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) -> usize {
    let n = poly.len().saturating_sub(2);
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
    n
}

/// `e` on one line (some parsers' messages span several).
fn one_line(e: &str) -> String {
    e.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Refuses a PLY header whose element counts the file cannot hold: the parser makes one
/// element per count, each taking memory even where it takes no bytes of the file (an
/// element without properties), so a 60-byte file could ask for billions. Every element
/// must have a property, and need at least one byte (two in ASCII: a number and a
/// separator; its properties' sizes in binary) of what follows the header.
fn check_ply_counts(bytes: &[u8]) -> Result<(), String> {
    let Some(end) = bytes.windows(10).position(|w| w == b"end_header") else {
        return Ok(()); // (the parser says what is wrong)
    };
    let header = String::from_utf8_lossy(&bytes[..end]);
    let body = bytes.len() - end;
    let ascii = header
        .lines()
        .any(|l| l.trim_start().starts_with("format ascii"));
    let size = |t: &str| match t {
        "char" | "uchar" | "int8" | "uint8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "double" | "float64" | "int64" | "uint64" => 8,
        _ => 4,
    };
    let mut elements: Vec<(String, u64, u64, usize)> = Vec::new(); // name, count, bytes, props
    for line in header.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["element", name, count, ..] => {
                let n = count
                    .parse::<u64>()
                    .map_err(|_| format!("bad PLY: element {name}: bad count {count:?}"))?;
                elements.push((name.to_string(), n, 0, 0));
            }
            ["property", "list", count_type, ..] => {
                if let Some(e) = elements.last_mut() {
                    e.2 += if ascii { 2 } else { size(count_type) };
                    e.3 += 1;
                }
            }
            ["property", ty, ..] => {
                if let Some(e) = elements.last_mut() {
                    e.2 += if ascii { 2 } else { size(ty) };
                    e.3 += 1;
                }
            }
            _ => {}
        }
    }
    for (name, n, per, props) in elements {
        if n > 0 && props == 0 {
            return Err(format!(
                "bad PLY: element {name}: {n} elements without properties"
            ));
        }
        if n.saturating_mul(per) > body as u64 {
            return Err(format!(
                "bad PLY: element {name}: {n} elements cannot fit in the file's {body} bytes after its header"
            ));
        }
    }
    Ok(())
}

fn load_ply(path: &Path) -> Result<Scene, String> {
    parse_ply(&std::fs::read(path).map_err(|e| e.to_string())?)
}

/// A PLY file's scene from its bytes (ASCII or binary, either byte order).
pub fn parse_ply(bytes: &[u8]) -> Result<Scene, String> {
    parse_ply_unchecked(bytes).and_then(validated)
}

fn parse_ply_unchecked(bytes: &[u8]) -> Result<Scene, String> {
    use ply_rs::ply::{DefaultElement, Property};
    check_ply_counts(bytes)?;
    let ply = ply_rs::parser::Parser::<DefaultElement>::new()
        .read_ply(&mut std::io::Cursor::new(bytes))
        .map_err(|e| format!("bad PLY: {}", one_line(&e.to_string())))?;
    let num = |p: Option<&Property>| -> Option<f32> {
        Some(match p? {
            Property::Char(v) => f32::from(*v),
            Property::UChar(v) => f32::from(*v) / 255.0,
            Property::Short(v) => f32::from(*v),
            Property::UShort(v) => f32::from(*v),
            Property::Int(v) => *v as f32,
            Property::UInt(v) => *v as f32,
            Property::Float(v) => *v,
            Property::Double(v) => *v as f32,
            _ => return None,
        })
    };
    let coord = |p: Option<&Property>| -> Option<f32> {
        Some(match p? {
            Property::UChar(v) => f32::from(*v),
            other => num(Some(other))?,
        })
    };
    let rgba = |e: &DefaultElement| -> Option<[f32; 4]> {
        let r = num(e.get("red"))?;
        Some([
            r,
            num(e.get("green"))?,
            num(e.get("blue"))?,
            num(e.get("alpha")).unwrap_or(1.0),
        ])
    };
    let verts = ply.payload.get("vertex").ok_or("no vertex element")?;
    let mut vertices = Vec::with_capacity(verts.len());
    let mut vcol = Vec::new();
    for v in verts {
        let p = [coord(v.get("x")), coord(v.get("y")), coord(v.get("z"))];
        match p {
            [Some(x), Some(y), Some(z)] => vertices.push([x, y, z]),
            _ => return Err("vertex without x, y, z".into()),
        }
        if let Some(c) = rgba(v) {
            vcol.push(c);
        }
    }
    let mut faces = Vec::new();
    let mut fcol = Vec::new();
    for f in ply.payload.get("face").map(Vec::as_slice).unwrap_or(&[]) {
        // A negative index is refused (not clamped to vertex 0): `validate` then refuses the
        // ones past the vertex array.
        let signed =
            |i: i64| u32::try_from(i).map_err(|_| format!("faces: vertex index {i} out of range"));
        let idx: Vec<u32> = match f.get("vertex_indices").or_else(|| f.get("vertex_index")) {
            Some(Property::ListInt(v)) => v
                .iter()
                .map(|&i| signed(i64::from(i)))
                .collect::<Result<_, _>>()?,
            Some(Property::ListUInt(v)) => v.clone(),
            Some(Property::ListUChar(v)) => v.iter().map(|&i| u32::from(i)).collect(),
            Some(Property::ListUShort(v)) => v.iter().map(|&i| u32::from(i)).collect(),
            Some(Property::ListShort(v)) => v
                .iter()
                .map(|&i| signed(i64::from(i)))
                .collect::<Result<_, _>>()?,
            Some(Property::ListChar(v)) => v
                .iter()
                .map(|&i| signed(i64::from(i)))
                .collect::<Result<_, _>>()?,
            _ => return Err("face without vertex_indices".into()),
        };
        let n = fan(&idx, &mut faces);
        if let Some(c) = rgba(f) {
            fcol.extend(std::iter::repeat_n(c, n));
        }
    }
    let mut m = Mesh::new(vertices, faces, GREY);
    if fcol.len() == m.faces.len() && !fcol.is_empty() {
        m.color = fcol;
    } else if vcol.len() == m.vertices.len() && !m.faces.is_empty() {
        m.validate()?;
        m.color = face_colors(&m.faces, &vcol);
    }
    Ok(Scene::from_mesh(m))
}

fn load_obj(path: &Path) -> Result<Scene, String> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, mats) = tobj::load_obj(path, &opts).map_err(|e| format!("bad OBJ: {e}"))?;
    obj_scene(models, mats.unwrap_or_default())
}

/// An OBJ file's scene from its bytes, without its material library (grey).
pub fn parse_obj(bytes: &[u8]) -> Result<Scene, String> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &opts, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("bad OBJ: {e}"))?;
    obj_scene(models, Vec::new()).and_then(validated)
}

fn obj_scene(models: Vec<tobj::Model>, mats: Vec<tobj::Material>) -> Result<Scene, String> {
    let mut scene = Scene::default();
    for model in models {
        let m = model.mesh;
        let vertices: Vec<[f32; 3]> = m
            .positions
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let faces: Vec<[u32; 3]> = m
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let mut color = GREY;
        if let Some(mat) = m.material_id.and_then(|i| mats.get(i)) {
            if let Some(kd) = mat.diffuse {
                color = [kd[0], kd[1], kd[2], mat.dissolve.unwrap_or(1.0)];
            }
        }
        let mut mesh = Mesh::new(vertices, faces, color);
        if m.vertex_color.len() == m.positions.len() && !m.vertex_color.is_empty() {
            let vcol: Vec<[f32; 4]> = m
                .vertex_color
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2], color[3]])
                .collect();
            mesh.validate()?;
            mesh.color = face_colors(&mesh.faces, &vcol);
        }
        scene.meshes.push(mesh);
    }
    Ok(scene)
}

fn load_gltf(path: &Path) -> Result<Scene, String> {
    let (doc, buffers, _) = gltf::import(path).map_err(|e| format!("bad glTF: {e}"))?;
    gltf_scene(&doc, &buffers)
}

/// A binary glTF's scene from its bytes (buffers embedded or as data URIs; no files read).
pub fn parse_glb(bytes: &[u8]) -> Result<Scene, String> {
    let (doc, buffers, _) = gltf::import_slice(bytes).map_err(|e| format!("bad glTF: {e}"))?;
    gltf_scene(&doc, &buffers).and_then(validated)
}

fn gltf_scene(doc: &gltf::Document, buffers: &[gltf::buffer::Data]) -> Result<Scene, String> {
    let mut scene = Scene::default();
    let mut stack: Vec<(gltf::Node, glam::Mat4)> =
        match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(s) => s.nodes().map(|n| (n, glam::Mat4::IDENTITY)).collect(),
            None => doc.nodes().map(|n| (n, glam::Mat4::IDENTITY)).collect(),
        };
    while let Some((node, parent)) = stack.pop() {
        let m = parent * glam::Mat4::from_cols_array_2d(&node.transform().matrix());
        for c in node.children() {
            stack.push((c, m));
        }
        let Some(mesh) = node.mesh() else { continue };
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let Some(p) = reader.read_positions() else {
                continue;
            };
            let vertices: Vec<[f32; 3]> = p
                .map(|q| m.transform_point3(glam::Vec3::from(q)).into())
                .collect();
            let idx: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..vertices.len() as u32).collect(),
            };
            let faces: Vec<[u32; 3]> = idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            let base = prim.material().pbr_metallic_roughness().base_color_factor();
            let mut mesh = Mesh::new(vertices, faces, srgb_rgba(base));
            if let Some(c) = reader.read_colors(0) {
                let vcol: Vec<[f32; 4]> = c
                    .into_rgba_f32()
                    .map(|c| {
                        [
                            c[0] * base[0],
                            c[1] * base[1],
                            c[2] * base[2],
                            c[3] * base[3],
                        ]
                    })
                    .collect();
                if vcol.len() == mesh.vertices.len() {
                    mesh.validate()?;
                    mesh.color = face_colors(&mesh.faces, &vcol)
                        .into_iter()
                        .map(srgb_rgba)
                        .collect();
                }
            }
            scene.meshes.push(mesh);
        }
    }
    Ok(scene)
}

/// glTF's linear colour to sRGB (misc3d's colours, and what the renderer draws), alpha kept.
fn srgb_rgba(c: [f32; 4]) -> [f32; 4] {
    let f = |x: f32| {
        let x = x.clamp(0.0, 1.0);
        if x <= 0.003_130_8 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        }
    };
    [f(c[0]), f(c[1]), f(c[2]), c[3]]
}

/// OFF (and COFF): `OFF`, `nv nf ne`, vertices, then `k i j ... [r g b [a]]` faces.
pub fn parse_off(text: &str) -> Result<Scene, String> {
    let mut lines = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty());
    let head = lines.next().ok_or("empty OFF file")?;
    let mut first: Vec<&str> = head.split_whitespace().collect();
    let kw = first.first().copied().unwrap_or("");
    if !kw.ends_with("OFF") {
        return Err("missing OFF header".into());
    }
    first.remove(0);
    let counts_line = if first.is_empty() {
        lines.next().ok_or("missing counts")?.to_string()
    } else {
        first.join(" ")
    };
    let counts: Vec<usize> = counts_line
        .split_whitespace()
        .map(|t| t.parse().map_err(|_| format!("bad count {t:?}")))
        .collect::<Result<_, _>>()?;
    let (nv, nf) = match counts[..] {
        [nv, nf, ..] => (nv, nf),
        _ => return Err("missing vertex/face counts".into()),
    };
    // vertex numbers may wrap across lines; faces are one per line (colours may follow)
    let body: Vec<&str> = lines.collect();
    let mut li = 0;
    // (counts are capped by what the text can hold: no allocation beyond the file's size)
    let want = nv
        .checked_mul(3)
        .filter(|&n| n <= text.len())
        .ok_or_else(|| {
            format!(
                "truncated OFF: {nv} vertices cannot fit in {} bytes",
                text.len()
            )
        })?;
    if nf > text.len() {
        return Err(format!(
            "truncated OFF: {nf} faces cannot fit in {} bytes",
            text.len()
        ));
    }
    let mut coords: Vec<f32> = Vec::with_capacity(want);
    while coords.len() < want {
        let line = body.get(li).ok_or("truncated OFF: missing vertices")?;
        li += 1;
        for t in line.split_whitespace() {
            coords.push(t.parse().map_err(|_| format!("bad vertex number {t:?}"))?);
        }
    }
    let vertices: Vec<[f32; 3]> = coords[..want]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let mut faces = Vec::with_capacity(nf.min(text.len()));
    // Geomview's colour after the indices (floats in [0, 1] or integers 0..255), per triangle
    let mut line_colors: Vec<[f32; 4]> = Vec::new();
    for _ in 0..nf {
        let line = body.get(li).ok_or("truncated OFF: missing faces")?;
        li += 1;
        let t: Vec<&str> = line.split_whitespace().collect();
        let k: usize = t[0]
            .parse()
            .map_err(|_| format!("bad face line {line:?}"))?;
        if t.len() <= k {
            return Err(format!("bad face line {line:?}"));
        }
        let poly: Vec<u32> = t[1..=k]
            .iter()
            .map(|x| {
                x.parse::<u32>()
                    .map_err(|_| format!("bad face index {x:?}"))
            })
            .collect::<Result<_, _>>()?;
        let n = fan(&poly, &mut faces);
        if let Some(c) = off_color(&t[k + 1..]) {
            line_colors.resize(faces.len() - n, GREY);
            line_colors.extend(std::iter::repeat_n(c, n));
        }
    }
    // misc3d's colours: `#c r g b a` comment lines after the faces (one, or one per face)
    let comment_colors: Vec<[f32; 4]> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("#c "))
        .filter_map(|l| off_color(&l.split_whitespace().collect::<Vec<_>>()))
        .collect();
    let mut mesh = Mesh::new(vertices, faces, GREY);
    if comment_colors.len() == 1 || (comment_colors.len() == nf && nf == mesh.faces.len()) {
        mesh.color = comment_colors;
    } else if !line_colors.is_empty() {
        line_colors.resize(mesh.faces.len(), GREY);
        mesh.color = line_colors;
    }
    validated(Scene::from_mesh(mesh))
}

/// An OFF colour `r g b [a]`: floats in [0, 1], or integers 0..255 (Geomview's two forms).
fn off_color(t: &[&str]) -> Option<[f32; 4]> {
    if t.len() < 3 {
        return None;
    }
    let v: Vec<f32> = t
        .iter()
        .take(4)
        .map(|x| x.parse::<f32>().ok())
        .collect::<Option<_>>()?;
    let ints = t.iter().take(4).all(|x| !x.contains(['.', 'e', 'E']));
    let scale = if ints && v.iter().any(|&x| x > 1.0) {
        255.0
    } else {
        1.0
    };
    let mut c = [1.0f32; 4];
    for (k, x) in v.iter().enumerate() {
        c[k] = (x / scale).clamp(0.0, 1.0);
    }
    Some(c)
}

/// `scene` when every mesh in it is valid (indices inside its vertex array, colours per
/// face or one): every parser's result goes through here.
fn validated(scene: Scene) -> Result<Scene, String> {
    for m in &scene.meshes {
        m.validate()?;
    }
    Ok(scene)
}

fn load_off(path: &Path) -> Result<Scene, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    parse_off(&text)
}

/// What a loaded scene holds, in bytes (vertices, faces, normals, colours, points).
pub fn held_bytes(s: &Scene) -> usize {
    let meshes: usize = s
        .meshes
        .iter()
        .map(|m| {
            12 * (m.vertices.len() + m.faces.len() + m.normals.len())
                + 16 * (m.color.len() + m.color2.len())
        })
        .sum();
    meshes
        + s.points
            .iter()
            .map(|p| 12 * p.positions.len() + 16 * p.colors.len())
            .sum::<usize>()
}

/// The fuzz targets' check of what a loader returned for `input` bytes: every mesh valid
/// (indices inside its vertex array) and the scene no larger than 64 bytes per byte of input
/// (an OFF polygon line `k i0 .. ik` of 2k + 2 bytes makes k - 2 triangles). Panics when not.
pub fn check_loaded(s: &Scene, input: usize) {
    for m in &s.meshes {
        if let Err(e) = m.validate() {
            panic!("invalid mesh loaded: {e}");
        }
    }
    let held = held_bytes(s);
    assert!(
        held <= 64 * input + 4096,
        "{held} bytes held from {input} bytes of input"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_reader() {
        let s = parse_off("OFF\n4 2 6\n0 0 0\n1 0 0\n1 1\n0\n0 1 0\n4 0 1 2 3\n3 0 2 3\n").unwrap();
        let m = &s.meshes[0];
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert!(m.validate().is_ok());
        assert!(parse_off("OFF\n4 1 0\n0 0 0\n")
            .unwrap_err()
            .contains("truncated"));
        let c = parse_off("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n").unwrap();
        assert_eq!(c.meshes[0].faces, vec![[0, 1, 2]]);
        assert_eq!(c.meshes[0].color, vec![[1.0, 0.0, 0.0, 1.0]]);
        // misc3d's comment colours: one per face, or one for all
        let text = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n\
                    #c 1.0 0.0 0.0 1.0\n#c 0.0 0.5 1.0 0.25\n";
        let m = parse_off(text).unwrap();
        assert_eq!(
            m.meshes[0].color,
            vec![[1.0, 0.0, 0.0, 1.0], [0.0, 0.5, 1.0, 0.25]]
        );
        let one = parse_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n#c 0.0 1.0 0.0 1.0\n");
        assert_eq!(one.unwrap().meshes[0].color, vec![[0.0, 1.0, 0.0, 1.0]]);
        assert!(parse_off("PLY\n").is_err());
    }
}
