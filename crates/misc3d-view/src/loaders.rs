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
    let r = match ext.as_str() {
        "ply" => load_ply(path),
        "obj" => load_obj(path),
        "glb" | "gltf" => load_gltf(path),
        "off" => load_off(path),
        _ => Err(format!(
            "unsupported file type {ext:?} (expected .npy, .ply, .off, .obj or .glb)"
        )),
    };
    let scene = r.map_err(|e| format!("{}: {e}", path.display()))?;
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

fn load_ply(path: &Path) -> Result<Scene, String> {
    use ply_rs::ply::{DefaultElement, Property};
    let mut f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let ply = ply_rs::parser::Parser::<DefaultElement>::new()
        .read_ply(&mut f)
        .map_err(|e| format!("bad PLY: {e}"))?;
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
        let idx: Vec<u32> = match f.get("vertex_indices").or_else(|| f.get("vertex_index")) {
            Some(Property::ListInt(v)) => v.iter().map(|&i| i.max(0) as u32).collect(),
            Some(Property::ListUInt(v)) => v.clone(),
            Some(Property::ListUChar(v)) => v.iter().map(|&i| u32::from(i)).collect(),
            Some(Property::ListUShort(v)) => v.iter().map(|&i| u32::from(i)).collect(),
            Some(Property::ListShort(v)) => v.iter().map(|&i| i.max(0) as u32).collect(),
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
    let mats = mats.unwrap_or_default();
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
    let mut coords: Vec<f32> = Vec::with_capacity((3 * nv).min(text.len()));
    while coords.len() < 3 * nv {
        let line = body.get(li).ok_or("truncated OFF: missing vertices")?;
        li += 1;
        for t in line.split_whitespace() {
            coords.push(t.parse().map_err(|_| format!("bad vertex number {t:?}"))?);
        }
    }
    let vertices: Vec<[f32; 3]> = coords[..3 * nv]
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
        if t.len() < k + 1 {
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
    Ok(Scene::from_mesh(mesh))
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

fn load_off(path: &Path) -> Result<Scene, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    parse_off(&text)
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
