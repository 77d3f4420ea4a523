//! OBJ + MTL: one `o` object per mesh with `v` positions and `vn` normals (global 1-based
//! indices), faces grouped under `usemtl` by colour in their original order, and one MTL
//! material per distinct colour of each mesh: `Kd` the colour, `d` its alpha, `Ka`/`Ks`/`Ns`
//! from the mesh's material constants.

use std::io::{Result, Write};

use super::{num, ExportMesh};

fn material_name(mesh: usize, color: u32) -> String {
    format!("mesh{mesh}_color{color}")
}

pub(crate) fn write<W: Write, M: Write>(
    w: &mut W,
    mtl: &mut M,
    mtl_name: &str,
    meshes: &[ExportMesh<'_>],
) -> Result<()> {
    writeln!(w, "# written by misc3d export_scene\nmtllib {mtl_name}")?;
    writeln!(mtl, "# written by misc3d export_scene")?;
    let mut base = 1usize;
    for (s, m) in meshes.iter().enumerate() {
        let (pal, idx) = m.palette();
        let [amb, _, spec, exponent, _] = m.material;
        for (k, c) in pal.iter().enumerate() {
            writeln!(mtl, "\nnewmtl {}", material_name(s, k as u32))?;
            writeln!(
                mtl,
                "Ka {} {} {}",
                num(amb * c[0]),
                num(amb * c[1]),
                num(amb * c[2])
            )?;
            writeln!(mtl, "Kd {} {} {}", num(c[0]), num(c[1]), num(c[2]))?;
            let sp = spec.min(1.0);
            writeln!(mtl, "Ks {} {} {}", num(sp), num(sp), num(sp))?;
            writeln!(mtl, "Ns {}", num(exponent))?;
            writeln!(mtl, "d {}", num(c[3]))?;
            writeln!(mtl, "illum 2")?;
        }
        writeln!(w, "o mesh{s}")?;
        for v in m.vertices {
            writeln!(w, "v {} {} {}", num(v[0]), num(v[1]), num(v[2]))?;
        }
        for n in m.normals {
            writeln!(w, "vn {} {} {}", num(n[0]), num(n[1]), num(n[2]))?;
        }
        let mut current = None;
        for (f, c) in m.faces.iter().zip(&idx) {
            if current != Some(*c) {
                writeln!(w, "usemtl {}", material_name(s, *c))?;
                current = Some(*c);
            }
            let [a, b, c] = f.map(|k| k as usize + base);
            writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
        }
        base += m.vertices.len();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn materials_per_colour_and_global_indices() {
        let s = scene();
        let (mut o, mut m) = (Vec::new(), Vec::new());
        write(&mut o, &mut m, "x.mtl", &s.meshes()).unwrap();
        let obj = String::from_utf8(o).unwrap();
        let mtl = String::from_utf8(m).unwrap();
        assert_eq!(mtl.matches("newmtl").count(), 4);
        assert!(mtl.contains("newmtl mesh0_color1\nKa 0.0 0.3 0.0\nKd 0.0 1.0 0.0"));
        assert!(mtl.contains("d 0.5\n"));
        assert!(obj.contains("f 5//5 6//6 7//7"));
        // Faces 0 and 3 share a colour but are not adjacent: four switches in mesh 0.
        assert_eq!(obj.matches("usemtl mesh0_").count(), 4);
    }
}
