//! Binary little-endian PLY: per vertex float32 position and normal and an 8-bit RGBA colour,
//! per face the indices (`uchar` count, `int` indices). All meshes are merged. Vertex colours
//! are what most readers take (Blender, `Open3D`, meshio, `MeshLab`, trimesh), so a mesh whose
//! faces differ in colour has its vertices split per face to keep every triangle's colour.
//! Point sets follow the meshes' vertices as vertices that no face uses (normal 0).

use std::io::{Result, Write};

use super::{byte, vertex_colored, ExportMesh, ExportPoints};

pub(crate) fn write<W: Write>(
    w: &mut W,
    meshes: &[ExportMesh<'_>],
    points: &[ExportPoints<'_>],
) -> Result<()> {
    let parts: Vec<_> = meshes.iter().map(vertex_colored).collect();
    let nv: usize = parts.iter().map(|m| m.vertices.len()).sum::<usize>()
        + points.iter().map(|p| p.positions.len()).sum::<usize>();
    let nf: usize = parts.iter().map(|m| m.faces.len()).sum();
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by misc3d export_scene\n\
         element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n\
         element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    )?;
    let mut rec = [0u8; 28];
    for m in &parts {
        for ((v, n), c) in m.vertices.iter().zip(&m.normals).zip(&m.colors) {
            for (k, x) in v.iter().chain(n).enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
            for k in 0..4 {
                rec[24 + k] = byte(c[k]);
            }
            w.write_all(&rec)?;
        }
    }
    for p in points {
        for (i, v) in p.positions.iter().enumerate() {
            rec = [0u8; 28];
            for (k, x) in v.iter().enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
            let c = p.color(i);
            for k in 0..4 {
                rec[24 + k] = byte(c[k]);
            }
            w.write_all(&rec)?;
        }
    }
    let mut frec = [0u8; 13];
    frec[0] = 3;
    let mut off = 0u32;
    for m in &parts {
        for f in &m.faces {
            for k in 0..3 {
                frec[1 + 4 * k..5 + 4 * k].copy_from_slice(&((f[k] + off) as i32).to_le_bytes());
            }
            w.write_all(&frec)?;
        }
        off += m.vertices.len() as u32;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn body_size_matches_the_header() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes(), &[]).unwrap();
        let text = String::from_utf8_lossy(&out);
        // The tetrahedron has per-face colours: 12 split vertices; the triangle keeps 3.
        assert!(text.contains("element vertex 15\n"));
        let end = out.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        assert_eq!(out.len() - end, 15 * 28 + 5 * 13);
        // Vertex 3 (first corner of the second face): green with alpha 0.5 -> 128.
        let v3 = end + 3 * 28;
        assert_eq!(&out[v3 + 24..v3 + 28], &[0, 255, 0, 128]);
    }
}
