// misc3d's phongLighting (misc3d-notes §4), the one lighting formula of the viewer's shaders
// (prepended to scene.wgsl, and through it to fast.wgsl and uniform.wgsl; the same formula as
// misc3d_core::lighting's Lighter::at_normal), in view coordinates, viewer at V = (0, 0, 1):
//   L = light / |light|, H = (L + V) / |L + V|; N·V > 0 picks the front colour, else the back
//   colour with N = -N (the callers pick); Is = specular |N·H|^exponent,
//   Id = diffuse max(N·L, 0), rgb = min(LI ((ambient + Id + sr Is) C + (1 - sr) Is), 1).
//
// `light`: the unit direction L and the intensity LI; `mat`: ambient, diffuse, specular,
// exponent; `nh_pow`: |N·H|^exponent, which the caller computes (pow, or by squaring for a
// whole exponent known to the pipeline).
fn phong(n: vec3<f32>, col: vec4<f32>, light: vec4<f32>, mat: vec4<f32>, sr: f32, nh_pow: f32) -> vec4<f32> {
    let Is = mat.z * nh_pow;
    let Id = mat.y * max(dot(n, light.xyz), 0.0);
    let rgb = min(light.w * ((mat.x + Id + sr * Is) * col.rgb + (1.0 - sr) * Is), vec3<f32>(1.0));
    return vec4<f32>(rgb, col.a);
}
