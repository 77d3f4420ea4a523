//! OFF: `OFF`, then `vertices faces edges` (the true edge count, unlike misc3d's `3·faces`),
//! the vertices, and one plain `3 i j k` line per face (0-based indices). The colours follow
//! the faces as comment lines `#c r g b a` (floats in [0, 1]): one line when every face has
//! the same colour, else one per face, in face order. Plain OFF readers (meshio, `PyVista`,
//! trimesh) skip the comments and load the geometry, where Geomview's colour after the indices
//! makes them fail; misc3d's reader takes the colours back. All meshes are merged.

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
    writeln!(
        w,
        "# misc3d: face colours (r g b a) follow the faces as '#c' comment lines"
    )?;
    writeln!(w, "{nv} {nf} {}", edge_count(meshes))?;
    for m in meshes {
        for v in m.vertices {
            writeln!(w, "{} {} {}", num(v[0]), num(v[1]), num(v[2]))?;
        }
    }
    for (o, m) in offsets(meshes) {
        for f in m.faces {
            writeln!(w, "3 {} {} {}", f[0] + o, f[1] + o, f[2] + o)?;
        }
    }
    let mut colors = meshes
        .iter()
        .flat_map(|m| (0..m.faces.len()).map(move |i| m.color(i)));
    let first = colors.clone().next();
    let same = first.is_some_and(|c0| colors.clone().all(|c| c == c0));
    let mut line = |c: [f64; 4]| {
        writeln!(
            w,
            "#c {} {} {} {}",
            num(c[0]),
            num(c[1]),
            num(c[2]),
            num(c[3])
        )
    };
    if same {
        if let Some(c) = first {
            line(c)?;
        }
    } else {
        colors.try_for_each(&mut line)?;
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
        assert!(lines[1].starts_with("# misc3d: face colours"));
        // Tetrahedron: 6 edges; triangle: 3.
        assert_eq!(lines[2], "7 5 9");
        // plain faces (what meshio and PyVista read), then the colours as comments
        assert_eq!(lines[10], "3 0 2 1");
        assert_eq!(lines[14], "3 4 5 6");
        assert_eq!(lines[15], "#c 1.0 0.0 0.0 1.0");
        assert_eq!(lines[19], "#c 0.2 0.4 0.6 1.0");
        assert_eq!(lines.len(), 20);
    }
}
