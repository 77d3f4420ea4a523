//! misc3d's lighting functions (`phongLighting`, `perspLighting`), material constants, and the
//! per-object normals the standard engine lights (`smooth` 0, 1 and k > 1, as misc3d defines them).
//!
//! Colours are straight RGBA in [0, 1]. Lighting returns one colour per triangle; the renderer
//! quantises it to 8 bits, as misc3d's `rgb()` does.
//!
//! | topic | file |
//! |---|---|
//! | [`Material`] (`material`, `materials.database`), [`Light`] (`light`), [`LightingKind`] | `mod.rs` |
//! | [`light`], [`Lighter`], [`Paint`], [`quantize`] (`phongLighting`, `perspLighting`, `rgb()`) | `phong.rs` |
//! | [`shade`], [`Shaded`], [`t2ve`], face normals (`smooth`) | `normals.rs` |

// Per-sample and per-channel loops index several arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result};
use crate::mesh::Vec3;

mod normals;
mod phong;

pub use normals::{face_normal_nan, face_normals_nan, shade, t2ve, Shaded};
pub use phong::{light, quantize, quantize4, Lighter};

/// Phong material constants (misc3d's `materials.database`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Ambient reflection.
    pub ambient: f64,
    /// Diffuse reflection.
    pub diffuse: f64,
    /// Specular reflection.
    pub specular: f64,
    /// Specular exponent.
    pub exponent: f64,
    /// Specular colour mix: 0 white, 1 the surface colour.
    pub sr: f64,
}

impl Material {
    /// misc3d's `"default"` material.
    pub const DEFAULT: Material = Material::new(0.3, 0.7, 0.1, 10.0, 0.0);
    /// misc3d's `"dull"` material.
    pub const DULL: Material = Material::new(0.3, 0.8, 0.0, 10.0, 0.0);
    /// misc3d's `"shiny"` material (the registered, 20 % brighter version).
    pub const SHINY: Material = Material::new(0.36, 0.72, 1.08, 20.0, 0.0);
    /// misc3d's `"metal"` material (the registered, 50 % brighter version).
    pub const METAL: Material = Material::new(0.45, 0.45, 1.5, 25.0, 0.5);

    /// A material from its five constants.
    pub const fn new(ambient: f64, diffuse: f64, specular: f64, exponent: f64, sr: f64) -> Self {
        Material {
            ambient,
            diffuse,
            specular,
            exponent,
            sr,
        }
    }

    /// A named material; unknown names are an error (misc3d silently falls back to default).
    ///
    /// # Errors
    /// `Error::Value` naming `material` for a name that is not in the database.
    pub fn named(name: &str) -> Result<Self> {
        match name {
            "default" => Ok(Self::DEFAULT),
            "dull" => Ok(Self::DULL),
            "shiny" => Ok(Self::SHINY),
            "metal" => Ok(Self::METAL),
            _ => Err(Error::value(
                "material",
                format!("unknown material {name:?}; expected default, dull, shiny or metal"),
            )),
        }
    }
}

/// Which built-in lighting function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightingKind {
    /// `phongLighting`.
    Phong,
    /// `perspLighting`.
    Persp,
}

/// What a mesh's triangles are painted with: front colours, back colours (`color2`; `None`:
/// the front ones), opacities and the material. Each of `color`, `color2` and `alpha` holds one
/// entry for all triangles or one per triangle.
#[derive(Debug, Clone, Copy)]
pub struct Paint<'a> {
    /// Front colours, straight RGBA in [0, 1].
    pub color: &'a [[f64; 4]],
    /// Back colours.
    pub color2: Option<&'a [[f64; 4]]>,
    /// Opacities (multiplying the colours' own alpha).
    pub alpha: &'a [f64],
    /// The material.
    pub material: Material,
}

/// A light: a direction (viewer coordinates) and an intensity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Direction towards the light.
    pub dir: Vec3,
    /// Intensity (misc3d's 4th element of `light`; default 1).
    pub intensity: f64,
}

impl Light {
    /// Parses misc3d's `light` vector of length 3 or 4.
    ///
    /// # Errors
    /// `Error::Shape` naming `light` unless there are 3 or 4 entries; `Error::Value` for a
    /// non-finite entry, a zero direction or a negative intensity.
    pub fn from_slice(v: &[f64]) -> Result<Self> {
        if v.len() != 3 && v.len() != 4 {
            return Err(Error::shape(
                "light",
                format!(
                    "expected 3 or 4 numbers (direction, optional intensity), got {}",
                    v.len()
                ),
            ));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::value("light", "entries must be finite"));
        }
        let dir = [v[0], v[1], v[2]];
        if dot(dir, dir) == 0.0 {
            return Err(Error::value("light", "the direction must not be zero"));
        }
        let intensity = if v.len() == 4 { v[3] } else { 1.0 };
        if intensity < 0.0 {
            return Err(Error::value(
                "light",
                "the intensity (4th element) must be >= 0",
            ));
        }
        Ok(Light { dir, intensity })
    }
}

#[inline]
fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn unit(a: Vec3) -> Vec3 {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Picks the colour of entry `i` from a per-triangle or single-colour array.
#[inline]
pub fn pick<T: Copy>(v: &[T], i: usize) -> T {
    if v.len() == 1 {
        v[0]
    } else {
        v[i]
    }
}

/// Checks a per-triangle array has 1 or `n` entries.
///
/// # Errors
/// `Error::Shape` naming `arg` for any other length.
pub fn check_len<T>(v: &[T], n: usize, arg: &'static str) -> Result<()> {
    if v.len() == 1 || v.len() == n {
        Ok(())
    } else {
        Err(Error::shape(
            arg,
            format!("expected 1 or {n} values (one per normal), got {}", v.len()),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_parsing() {
        assert!(Light::from_slice(&[1.0, 2.0]).is_err());
        assert_eq!(
            Light::from_slice(&[0.0, 0.0, 1.0, 0.5]).unwrap().intensity,
            0.5
        );
        assert!(Material::named("wood").is_err());
    }
}
