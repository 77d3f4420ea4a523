// The uniform-mesh opaque path (appended to scene.wgsl): meshes with one front colour, one back
// colour and one opacity (contour3d's output, most parametric surfaces) drawn one indexed draw
// per mesh from ordinary vertex buffers, with the mesh's colours and material in a uniform
// block (group 1, dynamic offset), so a fragment reads no storage buffer. The side comes from
// front_facing (counter-clockwise in view coordinates = (b - a) x (c - b) towards the viewer), as
// in fast.wgsl. Works on every device (no PRIMITIVE_INDEX needed).

struct MeshDraw {
    front: vec4<f32>,
    back: vec4<f32>,
    mat: vec4<f32>,        // ambient, diffuse, specular, exponent
    extra: vec4<f32>,      // sr, smooth, 0, 0
};

@group(1) @binding(0) var<uniform> md: MeshDraw;

// Pipelines with and without depth cueing (a pipeline constant, so that the common case pays
// nothing for it).
override depth_cueing: bool = false;
// The draw's specular exponent (also in md.mat.w), so that x^e by squaring folds.
override spec_exponent: f32 = 10.0;

fn cue_uni(c: vec4<f32>, z: f32) -> vec4<f32> {
    if (depth_cueing) {
        return depth_cue(c, z);
    }
    return c;
}

// x^exponent: by squaring for whole exponents below 64 (misc3d's materials use 10, 20 and 25;
// llvmpipe's pow is an exp2(log2) pair of polynomials), else pow.
fn spec_pow(x: f32) -> f32 {
    let e = spec_exponent;
    if (e != floor(e) || e >= 64.0 || e < 0.0) {
        return pow(x, e);
    }
    var k = u32(e);
    var b = x;
    var r = 1.0;
    for (var i = 0u; i < 6u; i++) {
        r = select(r, r * b, (k & 1u) != 0u);
        b = b * b;
        k = k >> 1u;
    }
    return r;
}

// `phong` with the material of the draw; the specular power is skipped where the material has
// no specular term.
fn shade_uni(n: vec3<f32>, col: vec4<f32>) -> vec4<f32> {
    var nh_pow = 0.0;
    if (md.mat.z > 0.0) {
        nh_pow = spec_pow(abs(dot(n, u.half.xyz)));
    }
    return phong(n, col, u.light, md.mat, md.extra.x, nh_pow);
}

// Flat shading, lit per face in the vertex stage: each triangle's first (provoking) vertex is a
// copy of its own that carries the face normal `nf` (the other corners are shared, with nf = 0
// unused), and the lit front and back colours reach the fragments unchanged (flat
// interpolation), so a fragment only picks its side. llvmpipe shades fragments in 4x4 blocks,
// so lighting ~5-pixel triangles per fragment cost ~3x their pixels; per face it costs one
// vertex.
struct UniFaceOut {
    @builtin(position) clip: vec4<f32>,
    // the lit front and back colours as RGBA8 (what the 8-bit target stores anyway): two
    // components to set up per triangle instead of eight
    @location(0) @interpolate(flat) colors: vec2<u32>,
    @location(1) vz: f32,
};

@vertex
fn vs_uni_face(@location(0) p: vec3<f32>, @location(1) nf: vec3<f32>) -> UniFaceOut {
    var out: UniFaceOut;
    let v = (u.view * vec4<f32>(p, 1.0)).xyz;
    out.clip = u.proj * vec4<f32>(v, 1.0);
    out.vz = v.z;
    // the face normal in view coordinates (zero for degenerate faces: ambient light only)
    let c = (u.nmat * vec4<f32>(nf, 0.0)).xyz;
    var n = c * inverseSqrt(max(dot(c, c), 1e-30));
    // the normal towards the viewer, whichever side is seen
    n = select(n, -n, n.z < 0.0);
    out.colors = vec2<u32>(pack4x8unorm(shade_uni(n, md.front)), pack4x8unorm(shade_uni(n, md.back)));
    return out;
}

@fragment
fn fs_uni_face(in: UniFaceOut, @builtin(front_facing) ff: bool) -> @location(0) vec4<f32> {
    return cue_uni(unpack4x8unorm(select(in.colors.y, in.colors.x, ff)), in.vz);
}

struct UniSmoothOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) vnorm: vec3<f32>,
    @location(1) vz: f32,
};

@vertex
fn vs_uni_smooth(@location(0) p: vec3<f32>, @location(1) nv: vec3<f32>) -> UniSmoothOut {
    var out: UniSmoothOut;
    let v = u.view * vec4<f32>(p, 1.0);
    out.clip = u.proj * v;
    out.vz = v.z;
    let m = (u.nmat * vec4<f32>(nv, 0.0)).xyz;
    let l = length(m);
    out.vnorm = vec3<f32>(1.0, 0.0, 0.0);
    if (l > 0.0) {
        out.vnorm = m / l;
    }
    return out;
}

@fragment
fn fs_uni_smooth(in: UniSmoothOut, @builtin(front_facing) ff: bool) -> @location(0) vec4<f32> {
    let n = on_side(in.vnorm, ff);
    return cue_uni(shade_uni(select(-n, n, ff), select(md.back, md.front, ff)), in.vz);
}
