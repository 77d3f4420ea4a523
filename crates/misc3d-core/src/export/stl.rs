//! Binary STL: an 80-byte header, the triangle count, then per triangle its unit normal, three
//! corners (float32) and a zero attribute word. All meshes are merged; STL has no standard
//! colour, so none is written.

use std::io::{Result, Write};

use super::ExportMesh;
use crate::mesh::{cross, normalize, sub};

pub(crate) fn write<W: Write>(w: &mut W, meshes: &[ExportMesh<'_>]) -> Result<()> {
    let mut header = [b' '; 80];
    let text = b"binary STL written by misc3d export_scene";
    header[..text.len()].copy_from_slice(text);
    w.write_all(&header)?;
    let nf: usize = meshes.iter().map(|m| m.faces.len()).sum();
    let nf = u32::try_from(nf).map_err(|_| std::io::Error::other("too many triangles for STL"))?;
    w.write_all(&nf.to_le_bytes())?;
    let mut rec = [0u8; 50];
    for m in meshes {
        for f in m.faces {
            let [a, b, c] = f.map(|k| m.vertices[k as usize]);
            let n = normalize(cross(sub(b, a), sub(c, b)));
            for (slot, v) in [n, a, b, c].iter().enumerate() {
                for (k, x) in v.iter().enumerate() {
                    let at = 12 * slot + 4 * k;
                    rec[at..at + 4].copy_from_slice(&(*x as f32).to_le_bytes());
                }
            }
            w.write_all(&rec)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn size_is_84_plus_50_per_triangle() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes()).unwrap();
        assert_eq!(out.len(), 84 + 50 * 5);
        assert_eq!(u32::from_le_bytes(out[80..84].try_into().unwrap()), 5);
        // First triangle (0, 2, 1) of the tetrahedron faces -z.
        let nz = f32::from_le_bytes(out[92..96].try_into().unwrap());
        assert_eq!(nz, -1.0);
    }
}
