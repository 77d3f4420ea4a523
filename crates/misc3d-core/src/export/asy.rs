//! ASY: an Asymptote program in misc3d's layout (vertices `V`, faces `F` built with
//! `triface_` from 1-based indices, one material per face), with the colours in 0–1 (misc3d
//! writes 0–255, which Asymptote clamps to white) and `opacity()` when some alpha < 1. All
//! meshes are merged.

use std::io::{Result, Write};

use super::{num, offsets, ExportMesh};

pub(crate) fn write<W: Write>(w: &mut W, meshes: &[ExportMesh<'_>]) -> Result<()> {
    w.write_all(
        b"// written by misc3d export_scene\n\nimport three;\n\nsize(20cm);\n\n\
          currentlight=Viewport;\n\ntypedef path3[] trimesh;\n\n// Vertices\ntriple[] V;\n",
    )?;
    let mut i = 0usize;
    for m in meshes {
        for v in m.vertices {
            writeln!(w, "V[{i}] = ({}, {}, {});", num(v[0]), num(v[1]), num(v[2]))?;
            i += 1;
        }
    }
    w.write_all(
        b"\nguide3 triface_(int i, int j, int k) {\n  guide3 gh; gh=V[i-1]--V[j-1]--V[k-1]--cycle;\n  \
          return gh;\n};\n\n// Faces\ntrimesh F;\n",
    )?;
    let mut i = 0usize;
    for (o, m) in offsets(meshes) {
        for f in m.faces {
            writeln!(
                w,
                "F[{i}] = triface_({}, {}, {});",
                f[0] + o + 1,
                f[1] + o + 1,
                f[2] + o + 1
            )?;
            i += 1;
        }
    }
    w.write_all(b"\n// Colors\nmaterial M[];\n")?;
    let translucent = meshes
        .iter()
        .any(|m| (0..m.faces.len()).any(|f| m.color(f)[3] < 1.0));
    let mut i = 0usize;
    for m in meshes {
        for f in 0..m.faces.len() {
            let c = m.color(f);
            write!(
                w,
                "M[{i}] = rgb({}, {}, {})",
                num(c[0]),
                num(c[1]),
                num(c[2])
            )?;
            if translucent {
                write!(w, " + opacity({})", num(c[3]))?;
            }
            w.write_all(b";\n")?;
            i += 1;
        }
    }
    w.write_all(b"\ndraw(surface(F), M);\n")
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn colours_are_fractions_with_opacity() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes()).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("V[6] = (2.0, 1.0, 0.0);"));
        assert!(text.contains("F[4] = triface_(5, 6, 7);"));
        assert!(text.contains("M[1] = rgb(0.0, 1.0, 0.0) + opacity(0.5);"));
        assert!(text.contains("M[4] = rgb(0.2, 0.4, 0.6) + opacity(1.0);"));
        assert!(text.ends_with("draw(surface(F), M);\n"));
    }
}
