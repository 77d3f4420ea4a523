//! IDTF, the text source of U3D (for 3-D PDF): one MODEL node and MESH resource per mesh with
//! vertex normals, one shader and material per mesh (diffuse colour and opacity from its first
//! face, as misc3d) and, where faces differ in colour, a diffuse colour list with one entry per
//! distinct RGBA and per-face colour indices (with the shader's `ATTRIBUTE_USE_VERTEX_COLOR`),
//! so per-triangle colours survive.

use std::io::{Result, Write};

use super::{num, ExportMesh};

const IDENTITY: &str = "\t\t\t\t1.000000 0.000000 0.000000 0.000000\n\
                        \t\t\t\t0.000000 1.000000 0.000000 0.000000\n\
                        \t\t\t\t0.000000 0.000000 1.000000 0.000000\n\
                        \t\t\t\t0.000000 0.000000 0.000000 1.000000\n";

fn parent<W: Write>(w: &mut W, name: &str) -> Result<()> {
    write!(
        w,
        "\tPARENT_LIST {{\n\t\tPARENT_COUNT 1\n\t\tPARENT 0 {{\n\t\t\tPARENT_NAME \"{name}\"\n\
         \t\t\tPARENT_TM {{\n{IDENTITY}\t\t\t}}\n\t\t}}\n\t}}\n"
    )
}

fn mesh<W: Write>(w: &mut W, m: &ExportMesh<'_>) -> Result<()> {
    let nf = m.faces.len();
    let nv = m.vertices.len();
    let per_face = !m.is_uniform();
    let (pal, idx) = m.palette();
    let ncol = if per_face { pal.len() } else { 0 };
    writeln!(w, "\t\t\tFACE_COUNT {nf}")?;
    writeln!(w, "\t\t\tMODEL_POSITION_COUNT {nv}")?;
    writeln!(w, "\t\t\tMODEL_NORMAL_COUNT {nv}")?;
    writeln!(w, "\t\t\tMODEL_DIFFUSE_COLOR_COUNT {ncol}")?;
    w.write_all(
        b"\t\t\tMODEL_SPECULAR_COLOR_COUNT 0\n\t\t\tMODEL_TEXTURE_COORD_COUNT 0\n\
          \t\t\tMODEL_BONE_COUNT 0\n\t\t\tMODEL_SHADING_COUNT 1\n\
          \t\t\tMODEL_SHADING_DESCRIPTION_LIST {\n\t\t\t\tSHADING_DESCRIPTION 0 {\n\
          \t\t\t\t\tTEXTURE_LAYER_COUNT 0\n\t\t\t\t\tSHADER_ID 0\n\t\t\t\t}\n\t\t\t}\n",
    )?;
    for list in ["MESH_FACE_POSITION_LIST", "MESH_FACE_NORMAL_LIST"] {
        writeln!(w, "\t\t\t{list} {{")?;
        for f in m.faces {
            writeln!(w, "\t\t\t\t{} {} {}", f[0], f[1], f[2])?;
        }
        w.write_all(b"\t\t\t}\n")?;
    }
    w.write_all(b"\t\t\tMESH_FACE_SHADING_LIST {\n")?;
    for _ in 0..nf {
        w.write_all(b"\t\t\t\t0\n")?;
    }
    w.write_all(b"\t\t\t}\n")?;
    if per_face {
        w.write_all(b"\t\t\tMESH_FACE_DIFFUSE_COLOR_LIST {\n")?;
        for c in &idx {
            writeln!(w, "\t\t\t\t{c} {c} {c}")?;
        }
        w.write_all(b"\t\t\t}\n")?;
    }
    for (list, data) in [
        ("MODEL_POSITION_LIST", m.vertices),
        ("MODEL_NORMAL_LIST", m.normals),
    ] {
        writeln!(w, "\t\t\t{list} {{")?;
        for v in data {
            writeln!(w, "\t\t\t\t{} {} {}", num(v[0]), num(v[1]), num(v[2]))?;
        }
        w.write_all(b"\t\t\t}\n")?;
    }
    if per_face {
        w.write_all(b"\t\t\tMODEL_DIFFUSE_COLOR_LIST {\n")?;
        for c in &pal {
            writeln!(
                w,
                "\t\t\t\t{} {} {} {}",
                num(c[0]),
                num(c[1]),
                num(c[2]),
                num(c[3])
            )?;
        }
        w.write_all(b"\t\t\t}\n")?;
    }
    Ok(())
}

pub(crate) fn write<W: Write>(w: &mut W, meshes: &[ExportMesh<'_>]) -> Result<()> {
    let ns = meshes.len();
    w.write_all(b"FILE_FORMAT \"IDTF\"\nFORMAT_VERSION 100\n\n")?;
    w.write_all(b"NODE \"GROUP\" {\n\tNODE_NAME \"Mesh_Group\"\n")?;
    parent(w, "<NULL>")?;
    w.write_all(b"}\n\n")?;
    for s in 0..ns {
        writeln!(w, "NODE \"MODEL\" {{\n\tNODE_NAME \"Mesh{s}\"")?;
        parent(w, "Mesh_Group")?;
        writeln!(w, "\tRESOURCE_NAME \"MeshResource{s}\"\n}}\n")?;
    }
    writeln!(w, "RESOURCE_LIST \"MODEL\" {{\n\tRESOURCE_COUNT {ns}")?;
    for (s, m) in meshes.iter().enumerate() {
        writeln!(
            w,
            "\tRESOURCE {s} {{\n\t\tRESOURCE_NAME \"MeshResource{s}\"\n\t\tMODEL_TYPE \"MESH\"\n\t\tMESH {{"
        )?;
        mesh(w, m)?;
        w.write_all(b"\t\t}\n\t}\n")?;
    }
    w.write_all(b"}\n\n")?;
    writeln!(w, "RESOURCE_LIST \"SHADER\" {{\n\tRESOURCE_COUNT {ns}")?;
    for (s, m) in meshes.iter().enumerate() {
        writeln!(w, "\tRESOURCE {s} {{\n\t\tRESOURCE_NAME \"Shader{s}\"")?;
        if !m.is_uniform() {
            // The per-face colour list is used only when the shader asks for it.
            w.write_all(b"\t\tATTRIBUTE_USE_VERTEX_COLOR \"TRUE\"\n")?;
        }
        writeln!(
            w,
            "\t\tSHADER_MATERIAL_NAME \"Material{s}\"\n\t\tSHADER_ACTIVE_TEXTURE_COUNT 0\n\t}}"
        )?;
    }
    w.write_all(b"}\n\n")?;
    writeln!(w, "RESOURCE_LIST \"MATERIAL\" {{\n\tRESOURCE_COUNT {ns}")?;
    for (s, m) in meshes.iter().enumerate() {
        let c = m.colors.first().copied().unwrap_or([1.0; 4]);
        let [amb, _, spec, exponent, _] = m.material;
        let sp = spec.min(1.0);
        writeln!(w, "\tRESOURCE {s} {{\n\t\tRESOURCE_NAME \"Material{s}\"")?;
        writeln!(
            w,
            "\t\tMATERIAL_AMBIENT {} {} {}",
            num(amb * c[0]),
            num(amb * c[1]),
            num(amb * c[2])
        )?;
        writeln!(
            w,
            "\t\tMATERIAL_DIFFUSE {} {} {}",
            num(c[0]),
            num(c[1]),
            num(c[2])
        )?;
        writeln!(
            w,
            "\t\tMATERIAL_SPECULAR {} {} {}",
            num(sp),
            num(sp),
            num(sp)
        )?;
        w.write_all(b"\t\tMATERIAL_EMISSIVE 0.0 0.0 0.0\n")?;
        writeln!(
            w,
            "\t\tMATERIAL_REFLECTIVITY {}",
            num((exponent / 128.0).clamp(0.0, 1.0))
        )?;
        writeln!(w, "\t\tMATERIAL_OPACITY {}\n\t}}", num(c[3]))?;
    }
    w.write_all(b"}\n\n")?;
    for s in 0..ns {
        writeln!(
            w,
            "MODIFIER \"SHADING\" {{\n\tMODIFIER_NAME \"Mesh{s}\"\n\tPARAMETERS {{\n\
             \t\tSHADER_LIST_COUNT 1\n\t\tSHADER_LIST_LIST {{\n\t\t\tSHADER_LIST 0 {{\n\
             \t\t\t\tSHADER_COUNT 1\n\t\t\t\tSHADER_NAME_LIST {{\n\
             \t\t\t\t\tSHADER 0 NAME: \"Shader{s}\"\n\t\t\t\t}}\n\t\t\t}}\n\t\t}}\n\t}}\n}}\n"
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::scene;
    use super::*;

    #[test]
    fn braces_balance_and_lists_are_counted() {
        let s = scene();
        let mut out = Vec::new();
        write(&mut out, &s.meshes()).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text.matches('{').count(), text.matches('}').count());
        assert_eq!(text.matches("NODE \"MODEL\"").count(), 2);
        assert!(text.contains("MODEL_DIFFUSE_COLOR_COUNT 3"));
        assert!(text.contains("MODEL_DIFFUSE_COLOR_COUNT 0"));
        assert!(text.contains("MATERIAL_DIFFUSE 0.2 0.4 0.6"));
        assert!(text.contains("MATERIAL_OPACITY 1.0"));
        assert_eq!(
            text.matches("ATTRIBUTE_USE_VERTEX_COLOR \"TRUE\"").count(),
            1
        );
    }
}
