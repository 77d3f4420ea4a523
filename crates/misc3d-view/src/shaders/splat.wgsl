// Tile-binned sprite splatting (`splat.rs`): one workgroup per TILE x TILE pixel tile, one
// invocation per pixel. The CPU has projected the sprites (pixel centre, depth, inverse radii)
// in draw order (opaque sprites first, then the translucent ones back to front) and listed,
// for every tile, the sprites that touch it, in that order. Each invocation walks its tile's
// list and does what the instanced draw's depth test and blending do to its pixel, in the
// same order: the same picture, without lavapipe's single-threaded per-primitive front end.

struct Sprite {
    x: f32,          // centre in pixels (framebuffer coordinates, y down)
    y: f32,
    z: f32,          // depth (clip z / w)
    irx: f32,        // 1 / radius in pixels, x and y
    iry: f32,
    color: u32,      // RGBA8
};

struct Params {
    size: vec2<u32>,     // target width, height
    tiles_x: u32,        // tiles per row
    n_tiles: u32,
    chunks: u32,         // lists per tile (one per CPU chunk, in draw order)
    n_opaque: u32,       // sprites [0, n_opaque) are opaque: replace colour and write depth
    load_base: u32,      // 1: start from `base` / `depth` (the pass before drew the box), 0: background
    _pad: u32,
    background: vec4<f32>,
};

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> sprites: array<Sprite>;
// starts[c * n_tiles + t] .. starts[c * n_tiles + t + 1]: chunk c's entries of tile t
@group(0) @binding(2) var<storage, read> starts: array<u32>;
@group(0) @binding(3) var<storage, read> entries: array<u32>;
@group(0) @binding(4) var base: texture_2d<f32>;
@group(0) @binding(5) var depth: texture_depth_2d;
@group(0) @binding(6) var out: texture_storage_2d<rgba8unorm, write>;

// keep in step with `splat::TILE`
const TILE: u32 = 8u;

// One invocation per pixel row of a tile (TILE pixels in registers): each sprite is loaded once
// per row rather than once per pixel, which is what llvmpipe pays for (scalar gathers).
@compute @workgroup_size(TILE, 1, 1)
fn splat(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let row = wg.y * TILE + lid.x;
    let x0 = wg.x * TILE;
    // colours in 8-bit units, the clear colour as the target holds it
    var col: array<vec4<f32>, TILE>;
    var dep: array<f32, TILE>;
    let bg = round(p.background * 255.0);
    for (var j = 0u; j < TILE; j++) {
        col[j] = bg;
        dep[j] = 1.0;
    }
    let inside = row < p.size.y;
    if (p.load_base != 0u && inside) {
        for (var j = 0u; j < TILE; j++) {
            let q = vec2<u32>(min(x0 + j, p.size.x - 1u), row);
            col[j] = round(textureLoad(base, q, 0) * 255.0);
            dep[j] = textureLoad(depth, q, 0);
        }
    }
    let py = f32(row) + 0.5;
    let tile = wg.y * p.tiles_x + wg.x;
    for (var ch = 0u; ch < p.chunks; ch++) {
        let o = ch * p.n_tiles + tile;
        let end = starts[o + 1u];
        for (var k = starts[o]; k < end; k++) {
            let i = entries[k];
            let s = sprites[i];
            let dy = (py - s.y) * s.iry;
            let dy2 = dy * dy;
            if (dy2 <= 1.0) {
                let src = unpack4x8unorm(s.color);
                let opaque = i < p.n_opaque;
                // ALPHA_BLENDING (rgb: src a, 1 - a; alpha: 1, 1 - a) into an 8-bit target,
                // rounded after every blend
                let a = src.a;
                let sw = src * 255.0 * vec4<f32>(a, a, a, 1.0);
                let keep = 1.0 - a;
                let src8 = src * 255.0;
                for (var j = 0u; j < TILE; j++) {
                    let dx = (f32(x0 + j) + 0.5 - s.x) * s.irx;
                    if (dx * dx + dy2 <= 1.0 && s.z <= dep[j]) {
                        if (opaque) {
                            col[j] = src8;
                            dep[j] = s.z;
                        } else {
                            col[j] = round(sw + col[j] * keep);
                        }
                    }
                }
            }
        }
    }
    if (inside) {
        for (var j = 0u; j < TILE; j++) {
            if (x0 + j < p.size.x) {
                textureStore(out, vec2<u32>(x0 + j, row), col[j] / 255.0);
            }
        }
    }
}
