//! The pipe protocol between Python and a viewer process: this side only decodes.
//!
//! Python is the client and the one encoder of requests (`misc3d.view._encode_scene` and
//! `_encode_slices`, with `struct`); the tests decode frames that encoder wrote
//! (`tests/reference/protocol/`, made by `tests/reference/protocol_frames.py`).
//! `misc3d-view --slices FILE` decodes its command line into the same [`SlicesRequest`].
//!
//! Frames, both ways: `u32 length (LE)` then `length` bytes. A request starts with an opcode
//! byte; a reply with a status byte (0 ok, 1 error) and a UTF-8 message. All numbers are little
//! endian. `SCENE` (opcode 1):
//!
//! ```text
//! u8 add; f32x4 background; f32x4 light; u8 bbox; u8 scale; u32 n_screen, n_screen x (u8 axis
//!   0/1/2 = x/y/z, f32 degrees)   -- misc3d's `screen` and `scale` for the first camera
//! f32 distance                    -- misc3d's perspective `distance` (0 = orthographic)
//! f32 depth                       -- misc3d's depth cueing (0 = off)
//! u32 n_meshes, then per mesh:
//!   u32 nv, u32 nf, u8 has_normals, u32 n_color, u32 n_color2, u32 n_alpha, u8 has_col_mesh,
//!   u8 fill, u32 smooth, f32x5 material (ambient, diffuse, specular, exponent, sr)
//!   f32 vertices[3 nv], [f32 normals[3 nv]], u32 faces[3 nf], f32 color[4 n_color],
//!   f32 color2[4 n_color2], f32 alpha[n_alpha], [f32 col_mesh[4]]
//! u32 n_point_sets, then per set:
//!   u32 k, u32 n_colors, u32 n_alphas, f32 radius, u8 sprites,
//!   f32 positions[3 k], f32 colors[4 n_colors], f32 alphas[n_alphas]
//! ```
//!
//! `SLICES` (5), slices3d's panel:
//!
//! ```text
//! u32 nx, ny, nz, frames; u8 four_d; f32 data[nx ny nz frames] (frames slowest, then x, y, z)
//! u8 has_vol2; [u32 frames2; u8 four_d2; f32 data2[nx ny nz frames2]]
//! u32 n_col1; f32 col1[4 n_col1]; f64 lo1, hi1
//! u8 has_scale2; [u32 n_col2; f32 col2[4 n_col2]; f64 lo2, hi2]
//! f32 alpha; u8 cross; f32x4 bg; f32x3 spacing; u32 width; u32x4 index
//! u32 n; main[n] (UTF-8); u32 n; layout[n] (UTF-8)
//! ```
//!
//! `SCREENSHOT` (2): `u32 width, u32 height`, then the UTF-8 path. `CLOSE` (3). `INFO` (4): the
//! adapter in use.

use crate::camera::Axis;
use crate::renderer::Settings;
use crate::scene::{Material, Mesh, Points, Scene};
use std::io::{Read, Write};

/// misc3d's camera arguments for a new scene's first view.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstView {
    /// `screen` rotations, in order.
    pub screen: Vec<(Axis, f32)>,
    /// `scale`: each axis to the same length.
    pub scale: bool,
    /// Perspective `distance` (0 = orthographic).
    pub distance: f32,
}

/// A request from Python.
#[derive(Debug)]
pub enum Command {
    /// Show a scene (replace, or add to the current one).
    Scene {
        /// Add to the current scene.
        add: bool,
        /// The scene.
        scene: Scene,
        /// Drawing options.
        settings: Option<Settings>,
        /// misc3d's `screen` rotations, `scale` and perspective `distance` for the first
        /// camera (ignored with `add`).
        view: Option<FirstView>,
    },
    /// Save a PNG of the current view.
    Screenshot {
        /// Output path.
        path: String,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// Show slices3d's panel of a volume (and an overlay).
    Slices(Box<SlicesRequest>),
    /// Close the window and exit.
    Close,
    /// Describe the GPU adapter.
    Info,
}

/// The volumes and options of a `SLICES` request, or of `misc3d-view --slices`.
#[derive(Debug)]
pub struct SlicesRequest {
    /// The base volume.
    pub vol1: crate::slices::VolumeData,
    /// The overlay.
    pub vol2: Option<crate::slices::VolumeData>,
    /// Colours, limits, layout, title and the starting point.
    pub opts: crate::slices::SlicesOptions,
}

impl SlicesRequest {
    /// The request for `vol1` (and the overlay `vol2`) drawn in `style` from the point `index`
    /// (`None`: the centre). The panel is `style.width` points wide, as the picture is
    /// pixels: slices3d's `scale` (`width = 800 * scale`).
    ///
    /// # Errors
    /// When `vol1` has no finite values.
    pub fn new(
        vol1: crate::slices::VolumeData,
        vol2: Option<crate::slices::VolumeData>,
        style: misc3d_core::volume::SlicesStyle,
        index: Option<[usize; 4]>,
    ) -> Result<Self, String> {
        let mut opts = crate::slices::SlicesOptions::defaults(&vol1, &style.main)?;
        opts.scale = style.width as f32 / 800.0;
        opts.style = style;
        opts.index = index;
        Ok(SlicesRequest { vol1, vol2, opts })
    }
}

/// What the pipe reader hands to the UI: a request, or why one could not be decoded.
pub type Incoming = Result<Command, String>;

/// A reply to Python.
#[derive(Debug, PartialEq)]
pub enum Reply {
    /// Success, with a message.
    Ok(String),
    /// Failure, with a message.
    Err(String),
}

/// Largest frame accepted (4 GiB would be a bug on the sender's side).
pub const MAX_FRAME: usize = 1 << 31;

/// Reads one frame; `Ok(None)` at a clean end of stream.
pub fn read_frame(r: &mut impl Read) -> std::io::Result<Option<Vec<u8>>> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(e),
    }
    let n = u32::from_le_bytes(len) as usize;
    if n > MAX_FRAME {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "frame too large",
        ));
    }
    let mut buf = Vec::new();
    r.take(n as u64).read_to_end(&mut buf)?;
    if buf.len() != n {
        return Err(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            "truncated frame",
        ));
    }
    Ok(Some(buf))
}

/// Writes one reply frame.
pub fn write_reply(w: &mut impl Write, r: &Reply) -> std::io::Result<()> {
    let (status, msg) = match r {
        Reply::Ok(m) => (0u8, m),
        Reply::Err(m) => (1u8, m),
    };
    let len = (1 + msg.len()) as u32;
    w.write_all(&len.to_le_bytes())?;
    w.write_all(&[status])?;
    w.write_all(msg.as_bytes())?;
    w.flush()
}

struct Cursor<'a> {
    b: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.b.len() < n {
            return Err(format!("truncated message reading {what}"));
        }
        let (h, t) = self.b.split_at(n);
        self.b = t;
        Ok(h)
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let s = self.take(4, what)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn f32s(&mut self, n: usize, what: &str) -> Result<Vec<f32>, String> {
        let bytes = n
            .checked_mul(4)
            .ok_or_else(|| format!("{what}: count too large"))?;
        let s = self.take(bytes, what)?;
        Ok(s.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
    fn u32s(&mut self, n: usize, what: &str) -> Result<Vec<u32>, String> {
        let bytes = n
            .checked_mul(4)
            .ok_or_else(|| format!("{what}: count too large"))?;
        let s = self.take(bytes, what)?;
        Ok(s.chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
    fn n(&mut self, what: &str) -> Result<usize, String> {
        self.u32(what).map(|x| x as usize)
    }
}

fn rows<const N: usize>(v: Vec<f32>) -> Vec<[f32; N]> {
    v.chunks_exact(N)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect()
}

/// Decodes a request frame.
pub fn decode(frame: &[u8]) -> Result<Command, String> {
    let mut c = Cursor { b: frame };
    match c.u8("opcode")? {
        1 => {
            let add = c.u8("add")? != 0;
            let bg = c.f32s(4, "background")?;
            let light = c.f32s(4, "light")?;
            let bbox = c.u8("bbox")? != 0;
            let scale = c.u8("scale")? != 0;
            let n_screen = c.n("n_screen")?;
            if n_screen > 1000 {
                return Err(format!("screen: {n_screen} rotations is too many"));
            }
            let mut screen = Vec::with_capacity(n_screen);
            for _ in 0..n_screen {
                let axis = match c.u8("screen axis")? {
                    0 => Axis::X,
                    1 => Axis::Y,
                    2 => Axis::Z,
                    a => return Err(format!("screen: bad axis {a}")),
                };
                let deg = c.f32s(1, "screen angle")?[0];
                if !deg.is_finite() {
                    return Err("screen: angles must be finite".into());
                }
                screen.push((axis, deg));
            }
            let distance = c.f32s(1, "distance")?[0];
            if !(0.0..=1.0).contains(&distance) {
                return Err(format!("distance: must lie in [0, 1], got {distance}"));
            }
            let depth = c.f32s(1, "depth")?[0];
            if !(0.0..=1.0).contains(&depth) {
                return Err(format!("depth: must lie in [0, 1], got {depth}"));
            }
            let settings = Settings {
                background: [bg[0], bg[1], bg[2], bg[3]],
                light: [light[0], light[1], light[2], light[3]],
                bbox,
                depth,
                ..Default::default()
            };
            let mut scene = Scene::default();
            for _ in 0..c.n("n_meshes")? {
                let nv = c.n("nv")?;
                let nf = c.n("nf")?;
                let has_normals = c.u8("has_normals")? != 0;
                let (ncol, ncol2, nalpha) = (c.n("n_color")?, c.n("n_color2")?, c.n("n_alpha")?);
                let has_col_mesh = c.u8("has_col_mesh")? != 0;
                let fill = c.u8("fill")? != 0;
                let smooth = c.u32("smooth")?;
                let m = c.f32s(5, "material")?;
                let vertices = rows::<3>(c.f32s(3 * nv, "vertices")?);
                let normals = if has_normals {
                    rows::<3>(c.f32s(3 * nv, "normals")?)
                } else {
                    vec![]
                };
                let faces: Vec<[u32; 3]> = c
                    .u32s(3 * nf, "faces")?
                    .chunks_exact(3)
                    .map(|f| [f[0], f[1], f[2]])
                    .collect();
                let mesh = Mesh {
                    vertices,
                    normals,
                    faces,
                    color: rows::<4>(c.f32s(4 * ncol, "color")?),
                    color2: rows::<4>(c.f32s(4 * ncol2, "color2")?),
                    alpha: c.f32s(nalpha, "alpha")?,
                    material: Material {
                        ambient: m[0],
                        diffuse: m[1],
                        specular: m[2],
                        exponent: m[3],
                        sr: m[4],
                    },
                    smooth,
                    fill,
                    col_mesh: if has_col_mesh {
                        let v = c.f32s(4, "col_mesh")?;
                        Some([v[0], v[1], v[2], v[3]])
                    } else {
                        None
                    },
                };
                mesh.validate()?;
                scene.meshes.push(mesh);
            }
            for _ in 0..c.n("n_point_sets")? {
                let k = c.n("k")?;
                let (nc, na) = (c.n("n_colors")?, c.n("n_alphas")?);
                let radius = c.f32s(1, "radius")?[0];
                let sprites = c.u8("sprites")? != 0;
                let p = Points {
                    positions: rows::<3>(c.f32s(3 * k, "positions")?),
                    colors: rows::<4>(c.f32s(4 * nc, "colors")?),
                    alphas: c.f32s(na, "alphas")?,
                    radius,
                    sprites,
                };
                p.validate()?;
                scene.points.push(p);
            }
            Ok(Command::Scene {
                add,
                scene,
                settings: Some(settings),
                view: Some(FirstView {
                    screen,
                    scale,
                    distance,
                }),
            })
        }
        2 => {
            let width = c.u32("width")?;
            let height = c.u32("height")?;
            if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
                return Err(format!("screenshot: size {width}x{height} out of range"));
            }
            let path = String::from_utf8(c.b.to_vec())
                .map_err(|_| "screenshot: path is not UTF-8".to_string())?;
            crate::check_image_path(std::path::Path::new(&path))
                .map_err(|e| format!("screenshot: {e}"))?;
            Ok(Command::Screenshot {
                path,
                width,
                height,
            })
        }
        5 => decode_slices(&mut c).map(|r| Command::Slices(Box::new(r))),
        3 => Ok(Command::Close),
        4 => Ok(Command::Info),
        op => Err(format!("unknown opcode {op}")),
    }
}

fn f64s(c: &mut Cursor<'_>, n: usize, what: &str) -> Result<Vec<f64>, String> {
    let s = c.take(n * 8, what)?;
    Ok(s.chunks_exact(8)
        .map(|b| f64::from_le_bytes(std::array::from_fn(|i| b[i])))
        .collect())
}

fn text(c: &mut Cursor<'_>, what: &str) -> Result<String, String> {
    let n = c.n(what)?;
    String::from_utf8(c.take(n, what)?.to_vec()).map_err(|_| format!("{what}: not UTF-8"))
}

fn scale(c: &mut Cursor<'_>, arg: &'static str) -> Result<misc3d_core::volume::ColorScale, String> {
    let n = c.n(arg)?;
    let cols: Vec<[f64; 4]> = c
        .f32s(4 * n, arg)?
        .chunks_exact(4)
        .map(|q| [q[0], q[1], q[2], q[3]].map(f64::from))
        .collect();
    let lim = f64s(c, 2, arg)?;
    misc3d_core::volume::ColorScale::new(cols, (lim[0], lim[1]), arg).map_err(|e| e.to_string())
}

fn decode_slices(c: &mut Cursor<'_>) -> Result<SlicesRequest, String> {
    use crate::slices::VolumeData;
    let dims = [c.n("nx")?, c.n("ny")?, c.n("nz")?];
    let frames = c.n("frames")?;
    let four_d = c.u8("four_d")? != 0;
    let n3 = dims
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or("volume too large")?;
    let count = |f: usize| {
        n3.checked_mul(f)
            .ok_or_else(|| "volume too large".to_string())
    };
    let vol1 = VolumeData::new(c.f32s(count(frames)?, "vol1")?, dims, frames, four_d)?;
    let vol2 = if c.u8("has_vol2")? != 0 {
        let f2 = c.n("frames2")?;
        let d2 = c.u8("four_d2")? != 0;
        Some(VolumeData::new(c.f32s(count(f2)?, "vol2")?, dims, f2, d2)?)
    } else {
        None
    };
    let scale1 = scale(c, "col1")?;
    let scale2 = if c.u8("has_scale2")? != 0 {
        Some(scale(c, "col2")?)
    } else {
        None
    };
    let alpha = f64::from(c.f32s(1, "alpha")?[0]);
    let cross = c.u8("cross")? != 0;
    let bg = c.f32s(4, "bg")?;
    let sp = c.f32s(3, "spacing")?;
    let width = c.u32("width")?;
    let idx = c.u32s(4, "index")?;
    let main = text(c, "main")?;
    let layout =
        misc3d_core::volume::Layout::parse(&text(c, "layout")?).map_err(|e| e.to_string())?;
    let style = misc3d_core::volume::SlicesStyle {
        scale1,
        scale2,
        alpha,
        cross,
        main,
        bg: [bg[0], bg[1], bg[2], bg[3]].map(f64::from),
        spacing: [sp[0], sp[1], sp[2]].map(f64::from),
        layout,
        width: width.clamp(16, 8192),
    };
    let index = [idx[0], idx[1], idx[2], idx[3]].map(|i| i as usize);
    SlicesRequest::new(vol1, vol2, style, Some(index))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame Python's encoder wrote (`tests/reference/protocol_frames.py`).
    fn frame(name: &str) -> Vec<u8> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let p = dir.join("../../tests/reference/protocol").join(name);
        std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    }

    #[test]
    fn python_scene_frames_decode_and_truncation_is_refused() {
        let bytes = frame("scene.bin");
        match decode(&bytes).unwrap() {
            Command::Scene {
                add,
                scene: s,
                view,
                settings,
            } => {
                // (what protocol_frames.py put in: a smoothed triangle with a wire colour and
                // two colours, one translucent point, added, perspective 0.2)
                assert!(add);
                let m = &s.meshes[0];
                assert_eq!(m.faces, vec![[0, 1, 2]]);
                assert_eq!(m.vertices[1], [1.0, 0.0, 0.0]);
                assert_eq!(m.normals.len(), 3);
                assert_eq!(m.col_mesh, Some([0.0, 0.0, 0.0, 1.0]));
                assert_eq!(m.smooth, 2);
                assert_eq!(m.color2, vec![[0.0, 0.0, 1.0, 1.0]]);
                assert_eq!(m.material.exponent, 25.0);
                assert_eq!(s.points[0].alphas, vec![0.5]);
                let v = view.unwrap();
                assert_eq!(v.distance, 0.2);
                assert_eq!(v.screen, vec![(Axis::Z, 40.0), (Axis::X, -60.0)]);
                assert_eq!(settings.unwrap().depth, 0.25);
            }
            c => panic!("{c:?}"),
        }
        for cut in [1, 10, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        // hostile frames: a perspective distance past 1, a face index past the vertices
        assert!(decode(&frame("scene_far.bin"))
            .unwrap_err()
            .contains("distance"));
        assert!(decode(&frame("scene_bad_index.bin"))
            .unwrap_err()
            .contains("out of range"));
    }

    #[test]
    fn python_slices_frame_decodes_into_the_request() {
        use misc3d_core::volume::{Layout, Voxels};
        let bytes = frame("slices.bin");
        let Command::Slices(r) = decode(&bytes).unwrap() else {
            panic!("not a slices request");
        };
        assert_eq!(r.vol1.dims(), [4, 3, 2, 1]);
        // value = 100 i + 10 j + k (C order, as numpy writes it)
        assert_eq!(r.vol1.get(3, 2, 1, 0), 321.0);
        assert!(r.vol2.is_some());
        let st = &r.opts.style;
        assert_eq!(st.layout, Layout::Clockwise);
        assert_eq!(st.main, "frame");
        assert_eq!(st.width, 400);
        assert_eq!(r.opts.scale, 0.5);
        assert_eq!(st.spacing, [1.0, 1.0, 2.0]);
        assert!(!st.cross);
        assert_eq!(r.opts.index, Some([1, 2, 0, 0]));
        assert_eq!(st.scale1.colors.len(), 2);
        for cut in [1, 20, bytes.len() - 1] {
            assert!(decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
    }
}
