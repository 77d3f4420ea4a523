// misc3d's scene: triangles (flat / averaged / interpolated normals), wire frames, point
// sprites (instanced) and the bounding box. Vertices are pulled from storage buffers by vertex_index so
// per-triangle colours need no de-indexing; `order` lists the triangles of each pass (opaque,
// then translucent sorted back to front, then wire-frame triangles).
//
// Lighting is `phong` (lighting.wgsl, prepended to this file).

struct Uniforms {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    nmat: mat4x4<f32>,
    light: vec4<f32>,      // unit direction in view coordinates, intensity
    viewport: vec4<f32>,   // width, height, point size (px), depth bias of lines
    counts: vec4<u32>,     // first wire triangle in `order`, 0, 0, 0
    half: vec4<f32>,       // H = (L + V)/|L + V| in view coordinates, 0
    cue: vec4<f32>,        // misc3d's depth cueing: depth (0 = off), max triangle z, 0, 0
    cue_bg: vec4<f32>,     // the colour it blends towards (the background's rgb)
};

// misc3d's depth cueing of a triangle's lit colour at view depth z:
// s = (1 + depth z) / (1 + depth max z), rgb = s rgb + (1 - s) bg (alpha kept).
fn depth_cue(c: vec4<f32>, z: f32) -> vec4<f32> {
    if (u.cue.x > 0.0) {
        let s = (1.0 + u.cue.x * z) / (1.0 + u.cue.x * u.cue.y);
        return vec4<f32>(s * min(c.rgb, vec3<f32>(1.0)) + (1.0 - s) * u.cue_bg.rgb, c.a);
    }
    return c;
}

struct MeshParams {
    mat: vec4<f32>,        // ambient, diffuse, specular, exponent
    extra: vec4<f32>,      // sr, smooth, has col_mesh, 0
    col_mesh: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;
@group(0) @binding(1) var<storage, read> pos: array<f32>;
@group(0) @binding(2) var<storage, read> nrm: array<f32>;
@group(0) @binding(3) var<storage, read> faces: array<u32>;
@group(0) @binding(4) var<storage, read> tris: array<u32>;      // front, back, mesh per triangle
@group(0) @binding(5) var<storage, read> meshes: array<MeshParams>;
@group(0) @binding(6) var<storage, read> order: array<u32>;

fn vpos(i: u32) -> vec3<f32> {
    let p = vec3<f32>(pos[3u * i], pos[3u * i + 1u], pos[3u * i + 2u]);
    return (u.view * vec4<f32>(p, 1.0)).xyz;
}

fn vnrm(i: u32) -> vec3<f32> {
    let n = vec3<f32>(nrm[3u * i], nrm[3u * i + 1u], nrm[3u * i + 2u]);
    let m = (u.nmat * vec4<f32>(n, 0.0)).xyz;
    let l = length(m);
    if (l > 0.0) {
        return m / l;
    }
    return vec3<f32>(1.0, 0.0, 0.0);
}

fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if (l > 0.0) {
        return v / l;
    }
    return vec3<f32>(0.0, 0.0, 0.0);
}

struct TriOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) tri: u32,
    @location(1) @interpolate(flat) fnorm: vec3<f32>,
    @location(2) vnorm: vec3<f32>,
    @location(3) @interpolate(flat) facez: f32,
    @location(4) @interpolate(flat) meanz: f32,
};

@vertex
fn vs_tri(@builtin(vertex_index) vi: u32) -> TriOut {
    let t = order[vi / 3u];
    let c = vi % 3u;
    let ia = faces[3u * t];
    let ib = faces[3u * t + 1u];
    let ic = faces[3u * t + 2u];
    let a = vpos(ia);
    let b = vpos(ib);
    let cc = vpos(ic);
    let face = safe_normalize(cross(b - a, cc - b));
    let m = meshes[tris[3u * t + 2u]];
    var out: TriOut;
    var flatn = face;
    if (m.extra.y > 0.5) {
        flatn = safe_normalize(vnrm(ia) + vnrm(ib) + vnrm(ic));
    }
    var idx = ia;
    var p = a;
    if (c == 1u) {
        idx = ib;
        p = b;
    } else if (c == 2u) {
        idx = ic;
        p = cc;
    }
    out.clip = u.proj * vec4<f32>(p, 1.0);
    out.tri = t;
    out.fnorm = flatn;
    out.facez = face.z;
    out.meanz = (a.z + b.z + cc.z) / 3.0;
    if (m.extra.y > 1.5) {
        out.vnorm = vnrm(idx);
    } else {
        out.vnorm = flatn;
    }
    return out;
}

@fragment
fn fs_tri(in: TriOut) -> @location(0) vec4<f32> {
    let t = in.tri;
    let m = meshes[tris[3u * t + 2u]];
    var n = in.fnorm;
    var front = n.z > 0.0;
    if (m.extra.y > 1.5) {
        front = in.facez > 0.0;
        n = on_side(in.vnorm, front);
    }
    return depth_cue(shade_side(n, front, t, m), in.meanz);
}

// An interpolated normal, normalised and kept on the side of the face it belongs to (`front`:
// the face's normal points to the viewer).
fn on_side(vnorm: vec3<f32>, front: bool) -> vec3<f32> {
    let n = safe_normalize(vnorm);
    if ((n.z > 0.0) != front) {
        return vec3<f32>(n.x, n.y, -n.z);
    }
    return n;
}

// Triangle t lit on the side seen: its front colour with `n`, or its back colour with `-n`.
fn shade_side(n: vec3<f32>, front: bool, t: u32, m: MeshParams) -> vec4<f32> {
    if (front) {
        return shade(n, unpack4x8unorm(tris[3u * t]), m);
    }
    return shade(-n, unpack4x8unorm(tris[3u * t + 1u]), m);
}

// `phong` with the material of a storage-buffer mesh (its exponent known at run time: pow).
fn shade(n: vec3<f32>, col: vec4<f32>, m: MeshParams) -> vec4<f32> {
    let H = safe_normalize(u.light.xyz + vec3<f32>(0.0, 0.0, 1.0));
    return phong(n, col, u.light, m.mat, m.extra.x, pow(abs(dot(n, H)), m.mat.w));
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_wire(@builtin(vertex_index) vi: u32) -> LineOut {
    let t = order[u.counts.x + vi / 6u];
    let corner = ((vi % 6u + 1u) / 2u) % 3u;
    let p = vpos(faces[3u * t + corner]);
    let m = meshes[tris[3u * t + 2u]];
    var out: LineOut;
    out.clip = u.proj * vec4<f32>(p, 1.0);
    out.clip.z = out.clip.z - u.viewport.w * out.clip.w;
    if (m.extra.z > 0.5) {
        out.color = m.col_mesh;
    } else {
        out.color = unpack4x8unorm(tris[3u * t]);
    }
    return out;
}

@fragment
fn fs_color(in: LineOut) -> @location(0) vec4<f32> {
    return in.color;
}

struct BoxIn {
    @location(0) p: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_box(v: BoxIn) -> LineOut {
    var out: LineOut;
    out.clip = u.proj * u.view * vec4<f32>(v.p, 1.0);
    out.clip.z = out.clip.z - u.viewport.w * out.clip.w;
    out.color = v.color;
    return out;
}

struct PtOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) color: vec4<f32>,
};

// One instance per point (xyz, radius in view units; rgba), in draw order (opaque points, then
// the translucent ones back to front); one triangle around the sprite's circle, its corner from vertex_index.
@vertex
fn vs_pt(@builtin(vertex_index) vi: u32, @location(0) pr: vec4<f32>, @location(1) color: vec4<f32>) -> PtOut {
    // one triangle around the unit circle (inradius 1): (0, 2), (-sqrt 3, -1), (sqrt 3, -1)
    let sx = select(select(1.7320508, -1.7320508, vi == 1u), 0.0, vi == 0u);
    let corner = vec2<f32>(sx, select(-1.0, 2.0, vi == 0u));
    var out: PtOut;
    out.clip = u.proj * (u.view * vec4<f32>(pr.xyz, 1.0));
    if (pr.w > 0.0) {
        out.clip = vec4<f32>(out.clip.xy + corner * pr.w * vec2<f32>(u.proj[0][0], u.proj[1][1]), out.clip.zw);
    } else {
        out.clip = vec4<f32>(out.clip.xy + corner * u.viewport.z / u.viewport.xy, out.clip.zw);
    }
    out.uv = corner;
    out.color = color;
    return out;
}

@fragment
fn fs_pt(in: PtOut) -> @location(0) vec4<f32> {
    if (dot(in.uv, in.uv) > 1.0) {
        discard;
    }
    return in.color;
}
