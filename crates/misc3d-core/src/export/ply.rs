//! Binary little-endian PLY: float32 positions and normals per vertex, and per face the
//! indices (`uchar` count, `int` indices) and an 8-bit RGBA colour. All meshes are merged.

use std::io::{Result, Write};

use super::{byte, offsets, ExportMesh};

pub(crate) fn write<W: Write>(w: &mut W, meshes: &[ExportMesh<'_>]) -> Result<()> {
    let nv: usize = meshes.iter().map(|m| m.vertices.len()).sum();
    let nf: usize = meshes.iter().map(|m| m.faces.len()).sum();
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by misc3d export_scene\n\
         element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         element face {nf}\nproperty list uchar int vertex_indices\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n\
         end_header\n"
    )?;
    let mut rec = [0u8; 24];
    for m in meshes {
        for (v, n) in m.vertices.iter().zip(m.normals) {
            for (k, x) in v.iter().chain(n).enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
            w.write_all(&rec)?;
        }
    }
    let mut frec = [0u8; 17];
    frec[0] = 3;
    for (o, m) in offsets(meshes) {
        for (i, f) in m.faces.iter().enumerate() {
            for k in 0..3 {
                frec[1 + 4 * k..5 + 4 * k].copy_from_slice(&((f[k] + o) as i32).to_le_bytes());
            }
            let c = m.color(i);
            for k in 0..4 {
                frec[13 + k] = byte(c[k]);
            }
            w.write_all(&frec)?;
        }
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
        write(&mut out, &s.meshes()).unwrap();
        let end = out.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        assert_eq!(out.len() - end, 7 * 24 + 5 * 17);
        // Second face's colour: green with alpha 0.5 -> 128.
        let f1 = end + 7 * 24 + 17;
        assert_eq!(&out[f1 + 13..f1 + 17], &[0, 255, 0, 128]);
    }
}
