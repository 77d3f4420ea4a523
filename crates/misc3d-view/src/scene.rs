//! The scene the viewer draws: indexed triangle meshes with misc3d's per-triangle attributes,
//! and point sprites (`Points3D`).

/// misc3d's material constants: ambient, diffuse, specular, exponent, sr.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Ambient term.
    pub ambient: f32,
    /// Diffuse term.
    pub diffuse: f32,
    /// Specular term.
    pub specular: f32,
    /// Specular exponent.
    pub exponent: f32,
    /// Mix of the specular colour between white (0) and the surface colour (1).
    pub sr: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self::named("default")
    }
}

impl Material {
    /// misc3d's `materials.database` (the core's table, in GPU precision); an unknown name
    /// falls back to `default`.
    pub fn named(name: &str) -> Self {
        let m = misc3d_core::lighting::Material::named(name)
            .unwrap_or(misc3d_core::lighting::Material::DEFAULT);
        Material {
            ambient: m.ambient as f32,
            diffuse: m.diffuse as f32,
            specular: m.specular as f32,
            exponent: m.exponent as f32,
            sr: m.sr as f32,
        }
    }
}

/// One `Triangles3D`: indexed vertices and per-triangle (or single) colours.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions in data coordinates.
    pub vertices: Vec<[f32; 3]>,
    /// Vertex normals (optional; computed from the faces when empty and `smooth > 0`).
    pub normals: Vec<[f32; 3]>,
    /// Triangles, 0-based vertex indices.
    pub faces: Vec<[u32; 3]>,
    /// Front colours, RGBA in [0, 1]: one, or one per triangle.
    pub color: Vec<[f32; 4]>,
    /// Back colours: empty (= `color`), one, or one per triangle.
    pub color2: Vec<[f32; 4]>,
    /// Opacities: one, or one per triangle (multiplied with the colours' alpha).
    pub alpha: Vec<f32>,
    /// Lighting constants.
    pub material: Material,
    /// misc3d's `smooth`: 0 flat, 1 averaged normals per triangle, >= 2 interpolated normals.
    pub smooth: u32,
    /// Filled triangles (true) or a wire frame (false).
    pub fill: bool,
    /// Edge colour: None (no edges when filled; the triangle colour for a wire frame).
    pub col_mesh: Option<[f32; 4]>,
}

impl Mesh {
    /// A mesh of one colour with misc3d's defaults.
    pub fn new(vertices: Vec<[f32; 3]>, faces: Vec<[u32; 3]>, color: [f32; 4]) -> Self {
        Mesh {
            vertices,
            faces,
            color: vec![color],
            alpha: vec![1.0],
            fill: true,
            ..Default::default()
        }
    }

    /// Checks indices and attribute lengths; a message naming the field on failure.
    pub fn validate(&self) -> Result<(), String> {
        let nv = self.vertices.len();
        let nf = self.faces.len();
        if let Some(f) = self
            .faces
            .iter()
            .find(|f| f.iter().any(|&i| i as usize >= nv))
        {
            return Err(format!(
                "faces: index in {f:?} out of range for {nv} vertices"
            ));
        }
        if !self.normals.is_empty() && self.normals.len() != nv {
            return Err(format!(
                "normals: expected {nv} rows, got {}",
                self.normals.len()
            ));
        }
        let ok = |n: usize, allow_empty: bool| (allow_empty && n == 0) || n == 1 || n == nf;
        if !ok(self.color.len(), false) {
            return Err(format!(
                "color: expected 1 or {nf} colours, got {}",
                self.color.len()
            ));
        }
        if !ok(self.color2.len(), true) {
            return Err(format!(
                "color2: expected 0, 1 or {nf} colours, got {}",
                self.color2.len()
            ));
        }
        if !ok(self.alpha.len(), false) {
            return Err(format!(
                "alpha: expected 1 or {nf} values, got {}",
                self.alpha.len()
            ));
        }
        if self.vertices.iter().flatten().any(|x| !x.is_finite()) {
            return Err("vertices: must be finite".into());
        }
        Ok(())
    }

    /// Front colour of triangle `i`, alpha multiplied in.
    pub fn front(&self, i: usize) -> [f32; 4] {
        let mut c = pick(&self.color, i);
        c[3] *= pick(&self.alpha, i);
        c
    }

    /// Back colour of triangle `i` (the front colour when there is no `color2`).
    pub fn back(&self, i: usize) -> [f32; 4] {
        if self.color2.is_empty() {
            return self.front(i);
        }
        let mut c = pick(&self.color2, i);
        c[3] *= pick(&self.alpha, i);
        c
    }

    /// Whether any triangle is translucent.
    pub fn translucent(&self) -> bool {
        self.alpha.iter().any(|&a| a < 1.0)
            || self.color.iter().chain(&self.color2).any(|c| c[3] < 1.0)
    }

    /// Vertex normals: the given ones, or the normalised mean of the adjacent triangles' unit
    /// normals (misc3d's smooth = 1 rule).
    pub fn vertex_normals(&self) -> Vec<[f32; 3]> {
        if self.normals.len() == self.vertices.len() {
            return self.normals.clone();
        }
        let mut acc = vec![[0f32; 3]; self.vertices.len()];
        for f in &self.faces {
            let [a, b, c] = f.map(|i| glam::Vec3::from(self.vertices[i as usize]));
            let n = (b - a).cross(c - b).normalize_or_zero();
            for &i in f {
                let s = &mut acc[i as usize];
                s[0] += n.x;
                s[1] += n.y;
                s[2] += n.z;
            }
        }
        acc.iter()
            .map(|s| {
                let v = glam::Vec3::from(*s);
                if v.length_squared() > 0.0 {
                    v.normalize().into()
                } else {
                    [1.0, 0.0, 0.0]
                }
            })
            .collect()
    }
}

fn pick<T: Copy>(v: &[T], i: usize) -> T {
    if v.len() == 1 {
        v[0]
    } else {
        v[i]
    }
}

/// Round sprites or points with per-point colours (`Points3D`).
#[derive(Clone, Debug, Default)]
pub struct Points {
    /// Positions in data coordinates.
    pub positions: Vec<[f32; 3]>,
    /// Colours: one, or one per point.
    pub colors: Vec<[f32; 4]>,
    /// Opacities: one, or one per point.
    pub alphas: Vec<f32>,
    /// Sprite radius in data units.
    pub radius: f32,
    /// Round sprites of `radius` (true) or small fixed-size points (false).
    pub sprites: bool,
}

impl Points {
    /// RGBA of point `i`, alpha multiplied in.
    pub fn rgba(&self, i: usize) -> [f32; 4] {
        let mut c = pick(&self.colors, i);
        c[3] *= pick(&self.alphas, i);
        c
    }

    /// Checks the attribute lengths.
    pub fn validate(&self) -> Result<(), String> {
        let k = self.positions.len();
        if !(self.colors.len() == 1 || self.colors.len() == k) {
            return Err(format!(
                "colors: expected 1 or {k}, got {}",
                self.colors.len()
            ));
        }
        if !(self.alphas.len() == 1 || self.alphas.len() == k) {
            return Err(format!(
                "alphas: expected 1 or {k}, got {}",
                self.alphas.len()
            ));
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!("radius: must be positive, got {}", self.radius));
        }
        Ok(())
    }
}

/// Everything one view draws.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Triangle meshes.
    pub meshes: Vec<Mesh>,
    /// Point sets.
    pub points: Vec<Points>,
}

impl Scene {
    /// A scene of one mesh.
    pub fn from_mesh(m: Mesh) -> Self {
        Scene {
            meshes: vec![m],
            points: vec![],
        }
    }

    /// Appends another scene (`add = TRUE`).
    pub fn extend(&mut self, other: Scene) {
        self.meshes.extend(other.meshes);
        self.points.extend(other.points);
    }

    /// Total number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.meshes.iter().map(|m| m.faces.len()).sum()
    }

    /// Data ranges `[min, max]` over every vertex and point (misc3d's `sceneRanges`); a unit
    /// box for an empty scene.
    pub fn ranges(&self) -> [[f32; 3]; 2] {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        let pts = self
            .meshes
            .iter()
            .flat_map(|m| m.faces.iter().flatten().map(|&i| m.vertices[i as usize]))
            .chain(self.points.iter().flat_map(|p| p.positions.iter().copied()));
        for p in pts {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if !lo[0].is_finite() {
            return [[-1.0; 3], [1.0; 3]];
        }
        [lo, hi]
    }
}
