// Tile-binned sprite splatting (`splat.rs`): tiles of TILE_W x TILE_H pixels, one invocation
// per tile. The CPU has projected the sprites (pixel centre, depth, radius)
// in draw order (opaque sprites first, then the translucent ones back to front) and listed,
// for every tile, the sprites that touch it, in that order. Each invocation walks its tile's
// list and does what the instanced draw's depth test and blending do to its pixels, in the
// same order: the same picture, without lavapipe's single-threaded per-primitive front end.

struct Sprite {
    x: f32,          // centre in pixels (framebuffer coordinates, y down)
    y: f32,
    z: f32,          // depth (clip z / w)
    r: f32,          // radius in pixels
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

// filled in by `splat.rs` (`TILE_W`, `TILE_H`)
const TILE_W: u32 = @TILE_Wu;
const TILE_H: u32 = @TILE_Hu;
// tiles per workgroup (`splat::STRIP`)
const STRIP: u32 = 8u;

// One pixel's colour (8-bit units) and depth.
struct Px {
    c: vec4<f32>,
    z: f32,
};

fn load_px(x: u32, y: u32) -> Px {
    let q = vec2<u32>(min(x, p.size.x - 1u), y);
    return Px(round(textureLoad(base, q, 0) * 255.0), textureLoad(depth, q, 0));
}

fn store_px(q: Px, x: u32, y: u32) {
    if (x < p.size.x) {
        textureStore(out, vec2<u32>(x, y), q.c / 255.0);
    }
}

// What the depth test and blending of the instanced draw do to pixel j of the row when the
// sprite covers columns lo..=hi of it: translucent sprites blend as ALPHA_BLENDING does
// (rgb: src a, 1 - a; alpha: 1, 1 - a) into an 8-bit target, rounded after every blend, and
// keep the depth (zw = +inf); opaque ones (alpha 1: keep = 0, sw = the colour) replace the
// colour by the same formula and write their depth (zw = z).
fn blend_px(q: Px, j: i32, lo: i32, hi: i32, z: f32, zw: f32, sw: vec4<f32>, keep: f32) -> Px {
    if (j >= lo && j <= hi && z <= q.z) {
        return Px(round(sw + q.c * keep), min(q.z, zw));
    }
    return q;
}

// One invocation per tile (its TILE_W x TILE_H pixels in registers, the per-pixel lines
// written out by `splat.rs` at the //@ markers: llvmpipe keeps a dynamically indexed array in
// memory): each sprite of the list is loaded once for the whole tile. A workgroup is a strip
// of STRIP tiles side by side: llvmpipe runs consecutive invocations as the lanes of one SIMD
// vector, so the lanes walk STRIP different tiles' lists and their sprite loads (cache misses
// in a large scene: the lists point all over the sprite array) overlap instead of stalling one
// after another.
@compute @workgroup_size(STRIP, 1, 1)
fn splat(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let tx = wg.x * STRIP + lid.x;
    if (tx >= p.tiles_x) {
        return;
    }
    let y0 = wg.y * TILE_H;
    let x0 = tx * TILE_W;
    // the clear colour as the 8-bit target holds it
    let bg = round(p.background * 255.0);
    //@INIT
    if (p.load_base != 0u) {
        //@LOAD
    }
    let py = f32(y0) + 0.5;
    let tile = wg.y * p.tiles_x + tx;
    for (var ch = 0u; ch < p.chunks; ch++) {
        let o = ch * p.n_tiles + tile;
        let end = starts[o + 1u];
        for (var k = starts[o]; k < end; k++) {
            let i = entries[k];
            let s = sprites[i];
            var src = unpack4x8unorm(s.color);
            var zw = 3.0e38;
            if (i < p.n_opaque) {
                src.a = 1.0;
                zw = s.z;
            }
            let sw = src * 255.0 * vec4<f32>(src.a, src.a, src.a, 1.0);
            let keep = 1.0 - src.a;
            let r2 = s.r * s.r;
            //@ROWS
        }
    }
    //@STORE
}
