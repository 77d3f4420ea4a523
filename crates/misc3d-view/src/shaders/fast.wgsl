// The fast opaque path (appended to scene.wgsl with `enable primitive_index;` where the device
// has the feature): an indexed draw, so each vertex is shaded once and reused, with the
// triangle found from primitive_index (`order[primitive_index]`), the flat face normal from
// screen derivatives and the side from front_facing (counter-clockwise in view coordinates =
// (b - a) x (c - b) towards the viewer). Meshes with smooth = 1 take the vertex-pulling path.

struct FastOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) vp: vec3<f32>,
    @location(1) vnorm: vec3<f32>,
};

@vertex
fn vs_fast(@builtin(vertex_index) vi: u32) -> FastOut {
    var out: FastOut;
    let p = vpos(vi);
    out.clip = u.proj * vec4<f32>(p, 1.0);
    out.vp = p;
    out.vnorm = vnrm(vi);
    return out;
}

@fragment
fn fs_fast(in: FastOut, @builtin(primitive_index) pid: u32, @builtin(front_facing) ff: bool) -> @location(0) vec4<f32> {
    let face = safe_normalize(cross(dpdx(in.vp), dpdy(in.vp)));
    let t = order[pid];
    let m = meshes[tris[3u * t + 2u]];
    var n = face;
    if ((n.z > 0.0) != ff) {
        n = -n;
    }
    if (m.extra.y > 1.5) {
        n = on_side(in.vnorm, ff);
    }
    return depth_cue(shade_side(n, ff, t, m), in.vp.z);
}
