//! OFF: `OFF`, then `vertices faces edges` (the true edge count, unlike misc3d's `3·faces`),
//! the vertices, and one `3 i j k r g b a` line per face (0-based indices, colour floats in
//! [0, 1], Geomview's per-face colour). All meshes are merged.

use std::collections::HashSet;
use std::io::{Result, Write};

use super::{num, offsets, ExportMesh};

/// The number of distinct undirected edges.
pub(crate) fn edge_count(meshes: &[ExportMesh<'_>]) -> usize {
    let mut edges = HashSet::new();
    for (o, m) in offsets(meshes) {
        for f in m.faces {
            for k in 0..3 {
                let (a, b) = (f[k] + o, f[(k + 1) % 3] + o);
                edges.insert((a.min(b), a.max(b)));
            }
        }
    }
    edges.len()
}

pub(crate) fn write<W: Write>(w: &mut W, meshes: &[ExportMesh<'_>]) -> Result<()> {
    let nv: usize = meshes.iter().map(|m| m.vertices.len()).sum();
    let nf: usize = meshes.iter().map(|m| m.faces.len()).sum();
    writeln!(w, "OFF")?;
    writeln!(w, "{nv} {nf} {}", edge_count(meshes))?;
    for m in meshes {
        for v in m.vertices {
            writeln!(w, "{} {} {}", num(v[0]), num(v[1]), num(v[2]))?;
        }
    }
    for (o, m) in offsets(meshes) {
        for (i, f) in m.faces.iter().enumerate() {
            let c = m.color(i);
            writeln!(
                w,
                "3 {} {} {} {} {} {} {}",
                f[0] + o,
                f[1] + o,
                f[2] + o,
                num(c[0]),
                num(c[1]),
                num(c[2]),
                num(c[3])
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn header_has_the_edge_count() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes()).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "OFF");
        // Tetrahedron: 6 edges; triangle: 3.
        assert_eq!(lines[1], "7 5 9");
        assert_eq!(lines[9], "3 0 2 1 1.0 0.0 0.0 1.0");
        assert_eq!(lines[13], "3 4 5 6 0.2 0.4 0.6 1.0");
    }
}
