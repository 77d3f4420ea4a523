//! Offscreen rendering on the GPU adapter (lavapipe in CI): reference pictures of misc3d's
//! scenes, and checks against values computed by hand (misc3d's lighting formula, a sphere's
//! silhouette, alpha blending order). One test at a time (`common::gpu_lock`).

mod common;

use common::*;
use misc3d_view::camera::Camera;
use misc3d_view::offscreen::Headless;
use misc3d_view::renderer::Settings;
use misc3d_view::scene::{Material, Mesh, Scene};
use std::sync::OnceLock;

fn gpu() -> &'static Headless {
    static H: OnceLock<Headless> = OnceLock::new();
    H.get_or_init(|| Headless::new().expect("no GPU adapter"))
}

fn shot(scene: &Scene, w: u32, h: u32) -> image::RgbaImage {
    let cam = Camera::default_for(scene.ranges());
    gpu()
        .screenshot(scene, &cam, &Settings::default(), w, h)
        .unwrap()
}

#[test]
fn adapter_is_vulkan_cpu() {
    let _g = gpu_lock();
    let info = gpu().adapter.get_info();
    eprintln!("adapter: {}", misc3d_view::offscreen::describe(&info));
    if std::env::var("MISC3D_ALLOW_ANY_ADAPTER").is_ok_and(|v| v == "1") {
        return;
    }
    assert_eq!(
        info.backend,
        egui_wgpu::wgpu::Backend::Vulkan,
        "expected lavapipe (Vulkan), got {info:?}"
    );
    assert_eq!(
        info.device_type,
        egui_wgpu::wgpu::DeviceType::Cpu,
        "expected lavapipe (CPU), got {info:?}"
    );
    assert_eq!(gpu().renderer.samples, 4, "MSAA 4x expected");
    assert!(
        gpu().renderer.has_fast_path(),
        "lavapipe has PRIMITIVE_INDEX: the indexed path is expected"
    );
}

/// A unit square in the plane z = 0 facing +z (counter-clockwise seen from +z).
fn square(z: f32, color: [f32; 4]) -> Mesh {
    let v = vec![
        [-1.0, -1.0, z],
        [1.0, -1.0, z],
        [1.0, 1.0, z],
        [-1.0, 1.0, z],
    ];
    Mesh::new(v, vec![[0, 1, 2], [0, 2, 3]], color)
}

/// misc3d's phongLighting for a normal facing the viewer and the default light (0, 0, 1):
/// H = N, so rgb = min((ambient + diffuse + sr·specular)·C + (1 - sr)·specular, 1).
fn phong_facing(m: Material, c: [f32; 3]) -> [u8; 3] {
    c.map(|x| {
        let v =
            ((m.ambient + m.diffuse + m.sr * m.specular) * x + (1.0 - m.sr) * m.specular).min(1.0);
        (v * 255.0).round() as u8
    })
}

/// `square(z, ...)` in `rgb` at alpha 0.5, lit by ambient light only (its colour exactly).
fn unlit_half_square(z: f32, rgb: [f32; 3]) -> Mesh {
    let mut m = square(z, [rgb[0], rgb[1], rgb[2], 1.0]);
    m.alpha = vec![0.5];
    m.material = Material {
        ambient: 1.0,
        diffuse: 0.0,
        specular: 0.0,
        exponent: 1.0,
        sr: 0.0,
    };
    m
}

/// White with `layers` composited on it in turn, each at alpha 0.5 (by hand).
fn halves_over_white(layers: &[[f32; 3]]) -> [u8; 3] {
    let over = |dst: [f32; 3], src: [f32; 3]| [0, 1, 2].map(|k| 0.5 * src[k] + 0.5 * dst[k]);
    layers
        .iter()
        .fold([1.0; 3], |d, &c| over(d, c))
        .map(|x| (x * 255.0).round() as u8)
}

fn close(a: &[u8], b: &[u8], tol: u8) -> bool {
    a.iter().zip(b).all(|(x, y)| x.abs_diff(*y) <= tol)
}

#[test]
fn lighting_matches_misc3d_formula_front_and_back() {
    let _g = gpu_lock();
    for name in ["default", "dull", "shiny", "metal"] {
        let mut m = square(0.0, [0.2, 0.5, 0.8, 1.0]);
        m.material = Material::named(name);
        m.color2 = vec![[0.9, 0.1, 0.3, 1.0]];
        let scene = Scene::from_mesh(m);
        // screen = {}: the data plane faces the viewer (the front colour); rotated 180 degrees
        // about y it is seen from behind (the back colour, lit the same way)
        let behind = [(misc3d_view::camera::Axis::Y, 180.0)];
        for (side, screen, rgb) in [
            ("front", &[][..], [0.2, 0.5, 0.8]),
            ("back", &behind[..], [0.9, 0.1, 0.3]),
        ] {
            let cam = Camera::misc3d([[-1.0; 3], [1.0; 3]], screen, true);
            let img = gpu()
                .screenshot(&scene, &cam, &Settings::default(), 64, 64)
                .unwrap();
            let want = phong_facing(Material::named(name), rgb);
            let got = img.get_pixel(32, 32);
            assert!(
                close(&got.0[..3], &want, 1),
                "{name} {side}: got {got:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn translucent_layers_blend_back_to_front_from_both_sides() {
    let _g = gpu_lock();
    // red (alpha .5) at z = +0.5, blue (alpha .5) at z = -0.5, listed near first
    let scene = Scene {
        meshes: vec![
            unlit_half_square(0.5, [1.0, 0.0, 0.0]),
            unlit_half_square(-0.5, [0.0, 0.0, 1.0]),
        ],
        points: vec![],
    };
    let r = [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]];
    let settings = Settings {
        background: [1.0, 1.0, 1.0, 1.0],
        ..Default::default()
    };
    // white, then blue at .5, then red at .5 on top
    let expect = |first: [f32; 3], second: [f32; 3]| halves_over_white(&[first, second]);
    let cam = Camera::misc3d(r, &[], true);
    let img = gpu().screenshot(&scene, &cam, &settings, 64, 64).unwrap();
    let want = expect([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
    assert!(
        close(&img.get_pixel(32, 32).0[..3], &want, 2),
        "front view: {:?} vs {want:?}",
        img.get_pixel(32, 32)
    );
    let cam = Camera::misc3d(r, &[(misc3d_view::camera::Axis::Y, 180.0)], true);
    let img = gpu().screenshot(&scene, &cam, &settings, 64, 64).unwrap();
    let want = expect([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    assert!(
        close(&img.get_pixel(32, 32).0[..3], &want, 2),
        "back view: {:?} vs {want:?}",
        img.get_pixel(32, 32)
    );
}

/// The ball drawn at 200 x 200 through `cam`: its foreground pixels, and the ball's radius in
/// view coordinates (the mesh's extent / half-range).
fn ball_picture(scene: &Scene, cam: &Camera) -> (Vec<(u32, u32)>, f32) {
    let img = gpu()
        .screenshot(scene, cam, &Settings::default(), 200, 200)
        .unwrap();
    let [lo, hi] = scene.ranges();
    let radius = (0..3).map(|k| (hi[k] - lo[k]) / 2.0).fold(0.0, f32::max) / cam.half.max_element();
    (foreground(&img, [255, 255, 255]), radius)
}

/// Asserts that `fg` covers the disc of `r_view` view units drawn through `cam` at 200 pixels
/// wide (1 / rr_half pixels per unit), within the relative tolerance `tol`.
fn assert_disc_area(fg: &[(u32, u32)], cam: &Camera, r_view: f32, tol: f32) {
    let r_px = r_view / cam.rr_half * 200.0 / 2.0;
    let disc = std::f32::consts::PI * r_px * r_px;
    let area = fg.len() as f32;
    assert!(
        (area / disc - 1.0).abs() < tol,
        "area {area} vs disc {disc}"
    );
}

#[test]
fn ball_silhouette_is_the_analytic_disc() {
    let _g = gpu_lock();
    let scene = ball();
    let cam = Camera::default_for(scene.ranges());
    // the ball of radius 2 fills its own data range: in view coordinates a sphere of radius
    // about 1
    let (fg, radius_view) = ball_picture(&scene, &cam);
    assert_disc_area(&fg, &cam, radius_view, 0.04);
    let (w, h) = (200u32, 200u32);
    let area = fg.len() as f32;
    let cx = fg.iter().map(|p| p.0 as f32).sum::<f32>() / area;
    let cy = fg.iter().map(|p| p.1 as f32).sum::<f32>() / area;
    assert!(
        (cx - w as f32 / 2.0).abs() < 2.0 && (cy - h as f32 / 2.0).abs() < 2.0,
        "centre {cx},{cy}"
    );
}

#[test]
fn ball_in_perspective_is_the_projected_disc() {
    let _g = gpu_lock();
    let scene = ball();
    let cam = Camera::default_for(scene.ranges()).with_perspective(0.2);
    // misc3d's x' = x / (1/d - z): seen from the eye at z = 1/d, a sphere of radius rho at the
    // origin has the silhouette radius rho / sqrt(1/d^2 - rho^2)
    let (fg, rho) = ball_picture(&scene, &cam);
    let e = 1.0 / 0.2f32;
    assert_disc_area(&fg, &cam, rho / (e * e - rho * rho).sqrt(), 0.05);
    // the plot range was refitted to the projected box: the picture is not the orthographic one
    let ortho = Camera::default_for(scene.ranges());
    assert!(
        cam.rr_half < ortho.rr_half,
        "{} vs {}",
        cam.rr_half,
        ortho.rr_half
    );
}

#[test]
fn sprites_are_round_and_occluded() {
    let _g = gpu_lock();
    let p = sprites(vec![[0.0, 0.0, 0.0]], vec![[0.0, 0.0, 1.0, 1.0]], 1.0, 0.5);
    let scene = Scene {
        meshes: vec![],
        points: vec![p.clone()],
    };
    let r = [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]];
    let cam = Camera::misc3d(r, &[], true);
    let img = gpu()
        .screenshot(&scene, &cam, &Settings::default(), 100, 100)
        .unwrap();
    let fg = foreground(&img, [255, 255, 255]);
    let r_px = 0.5 / cam.rr_half * 50.0;
    let disc = std::f32::consts::PI * r_px * r_px;
    assert!(
        (fg.len() as f32 / disc - 1.0).abs() < 0.06,
        "{} vs {disc}",
        fg.len()
    );
    // an opaque square in front hides it
    let mut s2 = Scene::from_mesh(square(0.9, [0.0, 1.0, 0.0, 1.0]));
    s2.points.push(p);
    let img = gpu()
        .screenshot(&s2, &cam, &Settings::default(), 100, 100)
        .unwrap();
    assert!(
        img.get_pixel(50, 50)[2] < 60,
        "sprite shows through: {:?}",
        img.get_pixel(50, 50)
    );
}

#[test]
fn wire_frame_draws_edges_only() {
    let _g = gpu_lock();
    let mut m = square(0.0, [1.0, 0.0, 0.0, 1.0]);
    m.fill = false;
    m.col_mesh = Some([0.0, 0.0, 0.0, 1.0]);
    let scene = Scene::from_mesh(m);
    let cam = Camera::misc3d([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]], &[], true);
    let img = gpu()
        .screenshot(&scene, &cam, &Settings::default(), 100, 100)
        .unwrap();
    let fg = foreground(&img, [255, 255, 255]);
    assert!(!fg.is_empty());
    assert!(
        fg.len() < 2000,
        "wire frame should be thin lines, {} px",
        fg.len()
    );
    // the centre of a triangle is background, the diagonal is drawn
    assert_eq!(img.get_pixel(70, 70).0[..3], [255, 255, 255]);
    // the diagonal from data (-1, -1) (bottom left) to (1, 1) (top right): x + y = 100 px
    assert!(
        fg.iter()
            .filter(|&&(x, y)| (x + y).abs_diff(100) <= 1 && (40..60).contains(&x))
            .count()
            >= 15
    );
}

#[test]
fn reference_scenes_match_snapshots() {
    let _g = gpu_lock();
    // tolerance: 8/255 per channel (lavapipe vs another Vulkan driver's rasterisation), at most
    // 1.5 % of pixels (anti-aliased edges)
    for (name, scene) in [
        ("ball", ball()),
        ("nested_nmix3", nested_nmix3()),
        ("teapot", teapot()),
        ("volcano", volcano()),
    ] {
        let img = shot(&scene, 128, 128);
        assert_image_close(&img, &format!("view_{name}"), 8, 0.015);
    }
}

#[test]
fn uniform_and_per_triangle_colour_paths_agree_flat_and_smooth() {
    let _g = gpu_lock();
    // one colour per mesh takes the uniform-block path; the same colour repeated per
    // triangle takes the PRIMITIVE_INDEX path: the pictures must be the same, flat and smooth
    for smooth in [0u32, 2] {
        let mut a = uv_sphere(40);
        a.smooth = smooth;
        a.material = Material::named("shiny");
        a.color2 = vec![[0.2, 0.4, 0.9, 1.0]];
        let mut b = a.clone();
        b.color = vec![a.color[0]; a.faces.len()];
        let (ia, ib) = (
            shot(&Scene::from_mesh(a.clone()), 160, 160),
            shot(&Scene::from_mesh(b), 160, 160),
        );
        let n = ia.pixels().count();
        let off = ia
            .pixels()
            .zip(ib.pixels())
            .filter(|(p, q)| !close(&p.0[..3], &q.0[..3], 2))
            .count();
        assert!(
            off * 1000 <= n,
            "smooth = {smooth}: {off} of {n} pixels differ between the two paths"
        );
        // the centre of the sphere faces the viewer: misc3d's formula with N = V
        let c = ia.get_pixel(80, 80).0;
        let want = phong_facing(a.material, [0.9, 0.3, 0.1]);
        let tol = if smooth == 0 { 12 } else { 4 };
        assert!(
            close(&c[..3], &want, tol),
            "smooth = {smooth}: {c:?} vs {want:?}"
        );
    }
    // smooth = 2 interpolates the normals: inside the disc neighbouring pixels differ little,
    // where flat shading shows facet edges
    let mut s = uv_sphere(12);
    s.smooth = 2;
    let flat = shot(&Scene::from_mesh(uv_sphere(12)), 160, 160);
    let smooth = shot(&Scene::from_mesh(s), 160, 160);
    let jumps = |img: &image::RgbaImage| {
        let mut k = 0;
        for y in 64..96 {
            for x in 64..96 {
                let (p, q) = (img.get_pixel(x, y).0, img.get_pixel(x + 1, y).0);
                if p[0].abs_diff(q[0]) > 6 {
                    k += 1;
                }
            }
        }
        k
    };
    eprintln!(
        "colour jumps: smooth {}, flat {}",
        jumps(&smooth),
        jumps(&flat)
    );
    assert!(
        jumps(&smooth) * 4 < jumps(&flat),
        "smooth {} vs flat {} colour jumps",
        jumps(&smooth),
        jumps(&flat)
    );
}

#[test]
fn translucent_sprites_blend_back_to_front() {
    let _g = gpu_lock();
    // the nearer blue sprite comes first in the data: drawn unsorted, red would end on top
    let p = sprites(
        vec![[0.0, 0.0, 0.5], [0.0, 0.0, -0.5]],
        vec![[0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 1.0]],
        0.5,
        0.3,
    );
    let r = [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]];
    let cam = Camera::misc3d(r, &[], true);
    // blue over (red over white) = (0.5, 0.25, 0.75)
    let want = [128u8, 64, 191];
    let points_only = Scene {
        meshes: vec![],
        points: vec![p.clone()],
    };
    // with a mesh in the scene the sprites take the multisampled path
    let mut tiny = square(-0.9, [0.0, 1.0, 0.0, 1.0]);
    for v in &mut tiny.vertices {
        v[0] = 0.8 + 0.05 * v[0];
        v[1] = 0.8 + 0.05 * v[1];
    }
    let mut with_mesh = Scene::from_mesh(tiny);
    with_mesh.points.push(p);
    for (what, scene) in [("points only", points_only), ("with a mesh", with_mesh)] {
        let img = gpu()
            .screenshot(&scene, &cam, &Settings::default(), 100, 100)
            .unwrap();
        let c = img.get_pixel(50, 50).0;
        assert!(close(&c[..3], &want, 3), "{what}: {c:?} vs {want:?}");
    }
}

#[test]
fn translucent_sprites_and_triangles_blend_in_one_depth_order() {
    let _g = gpu_lock();
    // A translucent red square at z = 0 between a blue sprite in front (z = 0.5) and a green
    // one behind (z = -0.5), all alpha 0.5: seen from the front, white -> green -> red ->
    // blue; from the back, white -> blue -> red -> green. (Drawing all sprites after all
    // triangles would put the far sprite over the square.)
    let mut scene = Scene::from_mesh(unlit_half_square(0.0, [1.0, 0.0, 0.0]));
    scene.points.push(sprites(
        vec![[0.0, 0.0, 0.5], [0.0, 0.0, -0.5]],
        vec![[0.0, 0.0, 1.0, 1.0], [0.0, 1.0, 0.0, 1.0]],
        0.5,
        0.3,
    ));
    let settings = Settings {
        background: [1.0, 1.0, 1.0, 1.0],
        ..Default::default()
    };
    let (red, green, blue) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let r = [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]];
    for (what, rot, want) in [
        ("front", vec![], halves_over_white(&[green, red, blue])),
        (
            "back",
            vec![(misc3d_view::camera::Axis::Y, 180.0)],
            halves_over_white(&[blue, red, green]),
        ),
    ] {
        let cam = Camera::misc3d(r, &rot, true);
        let img = gpu().screenshot(&scene, &cam, &settings, 100, 100).unwrap();
        let c = img.get_pixel(50, 50).0;
        assert!(close(&c[..3], &want, 3), "{what}: {c:?} vs {want:?}");
    }
}

/// image3d-like sprites (a jittered grid, heat colours with alpha (bin / n)², so some opaque
/// and most translucent, overlapping in depth) drawn by the instanced draw and by the compute
/// splat must give the same picture (8-bit rounding aside), in parallel and perspective views,
/// with and without the bounding box, and with plain (non-sprite) points.
#[test]
fn compute_splat_matches_instanced_sprites() {
    let _g = gpu_lock();
    use misc3d_view::renderer::{GpuScene, SpritePath};
    use misc3d_view::scene::Points;
    let n = 14;
    let (mut positions, mut colors) = (vec![], vec![]);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let h = ((i * 7 + j * 13 + k * 29) % 17) as f32 / 17.0;
                positions.push([i as f32 + 0.3 * h, j as f32 - 0.2 * h, k as f32 + 0.1 * h]);
                let t = ((i + 2 * j + 3 * k) % 8 + 1) as f32 / 8.0;
                colors.push([1.0, t, 0.5 * t, t * t]);
            }
        }
    }
    let sprites = Points {
        positions: positions.clone(),
        colors: colors.clone(),
        alphas: vec![1.0],
        radius: 0.9,
        sprites: true,
    };
    let dots = Points {
        positions,
        colors,
        alphas: vec![0.6],
        radius: 0.0,
        sprites: false,
    };
    // image3d without jitter: a regular grid, many sprites at exactly the same depth
    let grid = Points {
        positions: sprites
            .positions
            .iter()
            .enumerate()
            .map(|(i, _)| [(i / (n * n)) as f32, (i / n % n) as f32, (i % n) as f32])
            .collect(),
        ..sprites.clone()
    };
    let mut perspective = Camera::default_for([[0.0; 3], [n as f32; 3]]);
    perspective.orbit(30.0, 20.0);
    perspective.distance = 0.5;
    let mut parallel = perspective.clone();
    parallel.distance = 0.0;
    let cases = [
        ("sprites, parallel", &sprites, &parallel, false),
        ("sprites, perspective, box", &sprites, &perspective, true),
        ("points", &dots, &parallel, false),
        ("grid, parallel", &grid, &parallel, false),
    ];
    for (what, pts, cam, bbox) in cases {
        let scene = Scene {
            meshes: vec![],
            points: vec![pts.clone()],
        };
        let settings = Settings {
            background: [0.9, 0.95, 1.0, 1.0],
            bbox,
            point_px: 5.0,
            ..Default::default()
        };
        let (w, h) = (203, 150);
        let mut pics = vec![];
        for path in [SpritePath::Instanced, SpritePath::Compute] {
            let mut gpu_scene = GpuScene::new(&gpu().device, &gpu().renderer, &scene, cam);
            gpu_scene.set_sprite_path(path);
            assert_eq!(gpu_scene.uses_splat(), path == SpritePath::Compute);
            pics.push(
                gpu()
                    .screenshot_gpu(&mut gpu_scene, cam, &settings, w, h)
                    .unwrap(),
            );
        }
        let (a, b) = (&pics[0], &pics[1]);
        let bg = a.get_pixel(0, 0).0;
        let covered = a.pixels().filter(|p| p.0 != bg).count();
        assert!(
            covered > (w * h) as usize / 10,
            "{what}: only {covered} pixels drawn"
        );
        let mut off = 0;
        let mut worst = 0;
        for (p, q) in a.pixels().zip(b.pixels()) {
            let d =
                p.0.iter()
                    .zip(&q.0)
                    .map(|(x, y)| x.abs_diff(*y))
                    .max()
                    .unwrap();
            worst = worst.max(d);
            if d > 3 {
                off += 1;
            }
        }
        // edge pixels where the two disagree on a pixel centre lying on a sprite's circle
        let frac = off as f32 / (w * h) as f32;
        if frac > 0.002 {
            a.save(format!(
                "/tmp/splat_{}_instanced.png",
                what.replace([' ', ','], "_")
            ))
            .ok();
            b.save(format!(
                "/tmp/splat_{}_compute.png",
                what.replace([' ', ','], "_")
            ))
            .ok();
        }
        eprintln!("{what}: {off} pixels differ by > 3 (worst {worst}) of {covered} drawn");
        assert!(frac <= 0.002, "{what}: {off} pixels differ (worst {worst})");
    }
}

/// Where the splat's tile lists would pass their limit (huge sprites in a zoomed-in view), the
/// frame falls back to the instanced draw, the same picture; under the limit the splat draws.
#[test]
fn compute_splat_falls_back_to_instanced_past_its_entry_limit() {
    let _g = gpu_lock();
    use misc3d_view::renderer::{GpuScene, SpritePath};
    let p = sprites(
        vec![[0.0, 0.0, 0.5], [0.2, 0.1, -0.5], [-0.3, 0.0, 0.0]],
        vec![
            [0.0, 0.0, 1.0, 1.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
        ],
        0.5,
        0.4,
    );
    let scene = Scene {
        meshes: vec![],
        points: vec![p],
    };
    let cam = Camera::misc3d([[-1.0; 3], [1.0; 3]], &[], true);
    let settings = Settings::default();
    let shoot = |path, limit: Option<u64>| {
        let mut g = GpuScene::new(&gpu().device, &gpu().renderer, &scene, &cam);
        g.set_sprite_path(path);
        if let Some(l) = limit {
            g.set_splat_entry_limit(l);
        }
        let img = gpu()
            .screenshot_gpu(&mut g, &cam, &settings, 120, 100)
            .unwrap();
        (img, g.splatted())
    };
    let (instanced, s0) = shoot(SpritePath::Instanced, None);
    let (splat, s1) = shoot(SpritePath::Compute, None);
    let (fallback, s2) = shoot(SpritePath::Compute, Some(10));
    assert!(!s0 && s1 && !s2, "splatted: {s0} {s1} {s2}");
    assert_eq!(
        fallback.as_raw(),
        instanced.as_raw(),
        "the fallback is the instanced draw"
    );
    let off = splat
        .pixels()
        .zip(instanced.pixels())
        .filter(|(a, b)| a.0.iter().zip(&b.0).any(|(x, y)| x.abs_diff(*y) > 3))
        .count();
    assert!(off <= 24, "{off} pixels differ");
    // the sprites are there: blue over red over green in the middle
    let c = splat.get_pixel(60, 50).0;
    assert!(c[2] > c[0] && c[2] > c[1], "{c:?}");
}

/// On lavapipe (a CPU adapter) a points-only scene takes the compute splat by default; a
/// scene with triangles keeps the instanced sprites.
#[test]
fn points_only_scenes_take_the_splat_on_lavapipe() {
    let _g = gpu_lock();
    use misc3d_view::renderer::GpuScene;
    let p = sprites(vec![[0.0, 0.0, 0.0]], vec![[0.0, 0.0, 1.0, 1.0]], 0.5, 0.3);
    let cam = Camera::misc3d([[-1.0; 3], [1.0; 3]], &[], true);
    let points_only = Scene {
        meshes: vec![],
        points: vec![p.clone()],
    };
    let mut with_mesh = Scene::from_mesh(square(-0.9, [0.0, 1.0, 0.0, 1.0]));
    with_mesh.points.push(p);
    let cpu = gpu().adapter.get_info().device_type == egui_wgpu::wgpu::DeviceType::Cpu;
    for (scene, want) in [(points_only, cpu), (with_mesh, false)] {
        let mut g = GpuScene::new(&gpu().device, &gpu().renderer, &scene, &cam);
        gpu()
            .screenshot_gpu(&mut g, &cam, &Settings::default(), 60, 60)
            .unwrap();
        assert_eq!(g.splatted(), want);
    }
}

/// Frames of `scene` with and without hidden-face culling, and how many meshes the first
/// culled.
fn culled_and_full(
    scene: &Scene,
    cam: &Camera,
    px: u32,
) -> (image::RgbaImage, image::RgbaImage, usize) {
    let h = gpu();
    let mut g = misc3d_view::renderer::GpuScene::new(&h.device, &h.renderer, scene, cam);
    g.wait_for_closure_tests();
    let n = g.culled_meshes(cam, [px, px]);
    let s = Settings::default();
    let culled = h.screenshot_gpu(&mut g, cam, &s, px, px).unwrap();
    g.set_hidden_face_culling(false);
    assert_eq!(g.culled_meshes(cam, [px, px]), 0);
    let full = h.screenshot_gpu(&mut g, cam, &s, px, px).unwrap();
    (culled, full, n)
}

/// Pixels of `a` and `b` more than 2 levels apart in some channel.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| !close(&p.0, &q.0, 2))
        .count()
}

/// misc3d-core's isosurface of a ball of radius 1.5 on a 24³ grid over [-2, 2]³: closed as
/// indexed (no welding), normals toward decreasing values (inward).
fn contour_ball() -> Mesh {
    let n = 24;
    let g: Vec<f64> = (0..n)
        .map(|i| -2.0 + 4.0 * i as f64 / (n - 1) as f64)
        .collect();
    let vol = ndarray::Array3::from_shape_fn((n, n, n), |(i, j, k)| {
        g[i] * g[i] + g[j] * g[j] + g[k] * g[k]
    });
    let m = misc3d_core::isosurface::contour(vol.view(), 2.25, [&g, &g, &g], None).unwrap();
    let mut mesh = Mesh::new(m.vertices, m.faces, [0.9, 0.3, 0.1, 1.0]);
    mesh.color2 = vec![[0.1, 0.3, 0.9, 1.0]];
    mesh
}

#[test]
fn hidden_face_culling_keeps_the_picture_and_stays_off_where_it_would_not() {
    let _g = gpu_lock();
    // a UV sphere (closed only with its seam and poles welded), blue inside: culling the
    // wrong face would show the blue inner side of the far half
    let mut out = uv_sphere(48);
    out.color2 = vec![[0.1, 0.3, 0.9, 1.0]];
    let mut inward = out.clone();
    for f in &mut inward.faces {
        f.swap(1, 2);
    }
    let px = 128;
    for (name, m) in [
        ("outward", out.clone()),
        ("inward", inward),
        ("contour", contour_ball()),
    ] {
        let scene = Scene::from_mesh(m);
        let ortho = Camera::default_for(scene.ranges());
        for (view, cam) in [
            ("ortho", ortho.clone()),
            ("perspective", ortho.with_perspective(0.2)),
        ] {
            let (culled, full, n) = culled_and_full(&scene, &cam, px);
            assert_eq!(n, 1, "{name} {view}: not culled");
            let off = differing(&culled, &full);
            assert!(off <= 2, "{name} {view}: {off} pixels differ");
            // the picture is the sphere, not the background
            let fg = foreground(&full, [255, 255, 255]).len();
            assert!(fg > 2000, "{name} {view}: {fg} foreground pixels");
        }
    }
    // the eye inside the mesh's box (misc3d's distance 1 puts it at z = 1): no culling
    let scene = Scene::from_mesh(out.clone());
    let close_up = Camera::default_for(scene.ranges()).with_perspective(1.0);
    let (culled, full, n) = culled_and_full(&scene, &close_up, px);
    assert_eq!((n, differing(&culled, &full)), (0, 0));
    // zoomed 100x on a 1024-pixel target, the UV sphere's welded holes (~1e-6 of its size)
    // would reach 1/64 pixel: no culling (at 128 pixels they stay below it); the contour ball
    // needs no welding and stays culled
    let mut zoomed = Camera::default_for(scene.ranges());
    zoomed.zoom_by(100.0);
    let h = gpu();
    let g = misc3d_view::renderer::GpuScene::new(&h.device, &h.renderer, &scene, &zoomed);
    g.wait_for_closure_tests();
    assert_eq!(g.culled_meshes(&zoomed, [1024, 1024]), 0);
    assert_eq!(g.culled_meshes(&zoomed, [128, 128]), 1);
    let ball = Scene::from_mesh(contour_ball());
    let mut zoomed = Camera::default_for(ball.ranges());
    zoomed.zoom_by(100.0);
    let (culled, full, n) = culled_and_full(&ball, &zoomed, px);
    assert_eq!(n, 1);
    assert!(differing(&culled, &full) <= 2);
    // open (half the sphere), translucent, or wire frames: never culled
    let mut open = out.clone();
    open.faces.truncate(open.faces.len() / 2);
    let mut glass = out.clone();
    glass.alpha = vec![0.5];
    let mut wire = out;
    wire.fill = false;
    for m in [open, glass, wire] {
        let scene = Scene::from_mesh(m);
        let cam = Camera::default_for(scene.ranges());
        let (culled, full, n) = culled_and_full(&scene, &cam, px);
        assert_eq!((n, differing(&culled, &full)), (0, 0));
    }
}
