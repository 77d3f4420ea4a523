// Composites the resolved offscreen picture into egui's render pass (the callback's viewport,
// the same size in pixels as the picture): one texel per pixel, no filtering. Where the window
// is sRGB the texture is bound through an sRGB view, so the hardware decodes what the target
// re-encodes (no pow per pixel).
@group(0) @binding(0) var tex: texture_2d<f32>;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs(@builtin(vertex_index) vi: u32) -> Out {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    var o: Out;
    o.clip = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    o.uv = vec2<f32>(x, y);
    return o;
}

@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(tex));
    let p = clamp(vec2<i32>(floor(in.uv * vec2<f32>(size))), vec2<i32>(0), size - vec2<i32>(1));
    return textureLoad(tex, p, 0);
}
