//! Lighting, perspective, `renderScene`'s colours and depth cueing: a prepared scene into a
//! [`Picture`].

use rayon::prelude::*;

use super::{ComposeOptions, Lit, Prepared};
use crate::error::{Error, Result};
use crate::lighting::{self, pick, quantize, quantize4, Light, Lighter, LightingKind, Paint};
use crate::mesh::Vec3;
use crate::raster::{Picture, PointLayer, TriLayer};
use crate::view;

/// A mesh while composing: the mean z of each face and, for filled meshes, the lit, quantised
/// colour of each face (before depth cueing).
type Staged = (Vec<f64>, Option<Vec<[u8; 4]>>);

/// Triangles per parallel item when lighting: a plain loop per chunk, not rayon's per-item
/// splitting.
const LIGHT_CHUNK: usize = 4096;

impl Prepared {
    /// Lights every mesh with a built-in lighting function (evaluated by [`Prepared::compose`],
    /// one pass per mesh that lights, quantises and depth-cues).
    ///
    /// # Errors
    /// None at present (the lighting is evaluated by [`Prepared::compose`]).
    pub fn light_builtin(&mut self, kind: LightingKind, light: Light) -> Result<()> {
        for m in &mut self.meshes {
            m.lit = Lit::Builtin(kind, light);
        }
        Ok(())
    }

    /// Sets the lit colours of mesh `i` (from a user's lighting function): one straight RGBA row
    /// per triangle, in [0, 1].
    ///
    /// # Errors
    /// `Error::Value` naming `lighting` for a mesh number past the scene or values outside
    /// [0, 1]; `Error::Shape` for a colour count other than one per triangle.
    pub fn set_lit(&mut self, i: usize, colors: Vec<[f64; 4]>) -> Result<()> {
        let m = self
            .meshes
            .get_mut(i)
            .ok_or_else(|| Error::value("lighting", format!("no scene element {i}")))?;
        if colors.len() != m.len() {
            return Err(Error::shape(
                "lighting",
                format!(
                    "the lighting function must return one colour per triangle: expected ({}, 4), got ({}, 4)",
                    m.len(),
                    colors.len()
                ),
            ));
        }
        if colors.iter().flatten().any(|x| !(0.0..=1.0).contains(x)) {
            return Err(Error::value(
                "lighting",
                "the lighting function returned values outside [0, 1]",
            ));
        }
        m.lit = Lit::Colors(colors.into_iter().map(quantize4).collect());
        Ok(())
    }

    /// misc3d's perspective, `renderScene` colours and depth cueing: builds the [`Picture`].
    /// The faces move into the picture, so a prepared scene composes once.
    ///
    /// # Errors
    /// `Error::Value` naming `depth` outside [0, 1].
    pub fn compose(&mut self, opts: &ComposeOptions) -> Result<Picture> {
        if !(0.0..=1.0).contains(&opts.depth) {
            return Err(Error::value(
                "depth",
                format!("must lie in [0, 1], got {}", opts.depth),
            ));
        }
        let d = self.view.distance;
        let project = |v: Vec3| -> Vec3 {
            let p = view::perspective(v, d);
            let key = if d > 0.0 && 1.0 / d - v[2] <= 0.0 {
                f64::NAN // behind the viewer
            } else {
                view::depth_key(v[2], d)
            };
            [p[0], p[1], key]
        };
        // Per mesh, in one pass over the faces where possible: the mean z of each face and its
        // lit, quantised colour (before depth cueing, which needs the scene's largest mean z).
        // Orthographic views without depth cueing need no mean z here: the picture's depth
        // keys are the view z, and `TriLayer::zmeans` computes it when asked (SVG).
        let lazy_z = d == 0.0 && opts.depth == 0.0;
        let mut staged: Vec<Staged> = Vec::with_capacity(self.meshes.len());
        for m in &mut self.meshes {
            let v = &m.shaded.vertices;
            let faces = &m.shaded.faces;
            let n = faces.len();
            let zmean = |f: &[u32; 3]| {
                (v[f[0] as usize][2] + v[f[1] as usize][2] + v[f[2] as usize][2]) / 3.0
            };
            let zms = || -> Vec<f64> {
                if lazy_z {
                    Vec::new()
                } else {
                    faces.par_iter().map(zmean).collect()
                }
            };
            if !(opts.fill && m.fill) {
                staged.push((zms(), None));
                continue;
            }
            let view = [0.0, 0.0, 1.0];
            match std::mem::replace(&mut m.lit, Lit::No) {
                Lit::No => return Err(Error::value("lighting", "the scene has not been lit")),
                Lit::Colors(lit) => staged.push((zms(), Some(lit))),
                Lit::Builtin(kind, light) if m.flat => {
                    // Face normal, lighting and quantising with the mean z.
                    let l = Lighter::with_count(kind, &[], n, view, light, m.paint())?;
                    let mut zm = vec![0.0; if lazy_z { 0 } else { n }];
                    let mut q = vec![[0u8; 4]; n];
                    q.par_chunks_mut(LIGHT_CHUNK)
                        .zip(faces.par_chunks(LIGHT_CHUNK))
                        .enumerate()
                        .for_each(|(ci, (qc, fc))| {
                            if crate::cancel::requested() {
                                return; // a stop asked for: the picture is discarded
                            }
                            // A copy per chunk: its fields stay in registers across the loop.
                            let lit = l;
                            let i0 = ci * LIGHT_CHUNK;
                            lit.quantized_into(i0, qc, |j| {
                                let f = fc[j];
                                lighting::face_normal_nan(
                                    v[f[0] as usize],
                                    v[f[1] as usize],
                                    v[f[2] as usize],
                                )
                            });
                        });
                    if !lazy_z {
                        zm.par_iter_mut()
                            .zip(faces.par_iter())
                            .for_each(|(z, f)| *z = zmean(f));
                    }
                    staged.push((zm, Some(q)));
                }
                Lit::Builtin(kind, light) => {
                    // Subdivided meshes light the per-triangle inputs; others the object's own
                    // (1 or n) colours, without copies.
                    let normals = &m.shaded.normals;
                    let inputs = m.shaded.parent.as_ref().map(|_| m.lighting_inputs());
                    let l = match &inputs {
                        None => Lighter::new(kind, normals, view, light, m.paint())?,
                        Some((c, c2, a)) => {
                            let paint = Paint {
                                color: c,
                                color2: Some(c2),
                                alpha: a,
                                material: m.material,
                            };
                            Lighter::new(kind, normals, view, light, paint)?
                        }
                    };
                    let mut q = vec![[0u8; 4]; n];
                    q.par_chunks_mut(LIGHT_CHUNK)
                        .enumerate()
                        .for_each(|(ci, qc)| {
                            if crate::cancel::requested() {
                                return; // a stop asked for: the picture is discarded
                            }
                            let i0 = ci * LIGHT_CHUNK;
                            l.quantized_into(i0, qc, |j| normals[i0 + j]);
                        });
                    staged.push((zms(), Some(q)));
                }
            }
        }
        let mut zmax = staged
            .iter()
            .map(|(zm, _)| {
                zm.par_iter()
                    .copied()
                    .filter(|z| !z.is_nan())
                    .reduce(|| f64::NEG_INFINITY, f64::max)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        if !zmax.is_finite() {
            zmax = self
                .points
                .iter()
                .flat_map(|p| p.view.iter().map(|v| v[2]))
                .fold(f64::NEG_INFINITY, f64::max);
        }
        let depth = opts.depth;
        let bg = [
            f64::from(quantize(opts.col_bg[0])) / 255.0,
            f64::from(quantize(opts.col_bg[1])) / 255.0,
            f64::from(quantize(opts.col_bg[2])) / 255.0,
        ];
        let cue = move |c: [u8; 4], z: f64| -> [u8; 4] {
            if depth > 0.0 {
                let s = (1.0 + depth * z) / (1.0 + depth * zmax);
                let q = |k: usize| quantize(f64::from(c[k]) / 255.0 * s + bg[k] * (1.0 - s));
                [q(0), q(1), q(2), c[3]]
            } else {
                c
            }
        };
        let mut pic = Picture::default();
        for (m, (zm, q)) in self.meshes.iter_mut().zip(staged) {
            // The view coordinates become the picture's (in place; a no-op without
            // perspective), the faces move into it.
            let mut verts = std::mem::take(&mut m.shaded.vertices);
            if d > 0.0 {
                verts.par_iter_mut().for_each(|v| *v = project(*v));
            }
            let faces = std::mem::take(&mut m.shaded.faces);
            let n = faces.len();
            let (fill, mesh) = if !opts.fill {
                (None, Some(vec![quantize4(opts.col_mesh)]))
            } else if let Some(mut fill) = q {
                if depth > 0.0 {
                    fill.par_iter_mut()
                        .zip(zm.par_iter())
                        .for_each(|(c, &z)| *c = cue(*c, z));
                }
                let mesh = m.col_mesh.as_ref().map(|cm| {
                    if cm.len() == 1 {
                        vec![quantize4(cm[0])]
                    } else {
                        (0..n).map(|i| quantize4(cm[m.src(i)])).collect()
                    }
                });
                (Some(fill), mesh)
            } else {
                // A wire frame in col_mesh, or in its colour when there is none (misc3d's
                // makeTriangles default `col.mesh = color`).
                let src = m.col_mesh.as_ref().unwrap_or(&m.color);
                let mesh = if src.len() == 1 {
                    vec![quantize4(src[0])]
                } else {
                    (0..n).map(|i| quantize4(src[m.src(i)])).collect()
                };
                (None, Some(mesh))
            };
            pic.tris.push(TriLayer {
                verts,
                faces,
                zmean: zm,
                fill,
                mesh,
            });
        }
        // Sprite radius: data units through the linear part of the view (geometric mean scale).
        let m = &self.view.matrix;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        let lin = det.abs().cbrt();
        for p in &self.points {
            let pos: Vec<Vec3> = p.view.iter().map(|&v| project(v)).collect();
            let radius: Vec<f64> = if d > 0.0 {
                p.view
                    .iter()
                    .map(|v| p.radius * lin / (1.0 / d - v[2]))
                    .collect()
            } else {
                vec![p.radius * lin]
            };
            let n = p.view.len();
            let one = p.colors.len() == 1 && p.alphas.len() == 1 && depth == 0.0;
            let colors: Vec<[u8; 4]> = if one {
                let c = p.colors[0];
                vec![quantize4([c[0], c[1], c[2], c[3] * p.alphas[0]])]
            } else {
                (0..n)
                    .map(|i| {
                        let c = pick(&p.colors, i);
                        cue(
                            quantize4([c[0], c[1], c[2], c[3] * pick(&p.alphas, i)]),
                            p.view[i][2],
                        )
                    })
                    .collect()
            };
            pic.points.push(PointLayer {
                pos,
                z: p.view.iter().map(|v| v[2]).collect(),
                radius,
                colors,
                round: p.sprites,
            });
        }
        Ok(pic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::scene::{make_view, prepare, prepare_scene, scene_ranges, ViewSpec};
    use crate::testing::red_mesh;
    use crate::view::IDENTITY;

    #[test]
    fn pipeline_on_one_triangle() {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]];
        let f = [[0u32, 1, 2]];
        let mesh = red_mesh(&v, &f);
        let r = scene_ranges(&[mesh], &[], [None; 3]).unwrap();
        assert_eq!(r[2], [0.0, 1.0]);
        let spec = ViewSpec {
            screen: vec![],
            scale: true,
            aspect: [1.0, 1.0],
            r_mat: IDENTITY,
            add: false,
            distance: 0.0,
        };
        let view = make_view(&r, &spec).unwrap();
        // `prepare_scene` does the three steps: the same view and mesh.
        let one = prepare_scene(&[mesh], &[], [None; 3], &spec).unwrap();
        assert_eq!(one.view.matrix, view.matrix);
        let mut p = prepare(&[mesh], &[], view).unwrap();
        assert_eq!(one.meshes[0].shaded.vertices, p.meshes[0].shaded.vertices);
        assert_eq!(one.meshes[0].shaded.faces, p.meshes[0].shaded.faces);
        // A bad index in the second mesh: named with its element, by either path.
        let bad = red_mesh(&v, &[[0, 1, 3]]);
        for e in [
            prepare_scene(&[mesh, bad], &[], [None; 3], &spec).unwrap_err(),
            prepare(&[mesh, bad], &[], make_view(&r, &spec).unwrap()).unwrap_err(),
        ] {
            assert!(e.to_string().contains("scene element 1"), "{e}");
        }
        let front = Light::from_slice(&[0.0, 0.0, 1.0]).unwrap();
        p.light_builtin(LightingKind::Phong, front).unwrap();
        let pic = p.compose(&ComposeOptions::default()).unwrap();
        assert_eq!(pic.tris[0].verts[0], [-1.0, -1.0, -1.0]);
        assert_eq!(pic.tris[0].fill.as_ref().unwrap().len(), 1);
    }
}
