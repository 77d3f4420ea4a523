//! egui UI tests, headless (egui_kittest): the level slider re-contours, the reset button
//! restores the camera, dragging orbits.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use misc3d_view::app::{App, View, VolumeSource};
use misc3d_view::npy::Volume;

fn ball_volume(n: usize) -> Volume {
    let x = |i: usize| -2.0 + 4.0 * i as f32 / (n - 1) as f32;
    let mut data = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                data.push(x(i) * x(i) + x(j) * x(j) + x(k) * x(k));
            }
        }
    }
    Volume {
        dims: [n, n, n],
        frames: 1,
        data,
    }
}

fn harness() -> Harness<'static, App> {
    let view = View::from_volume(
        "ball",
        VolumeSource::new(ball_volume(16), Some(2.0), [1.0, 0.0, 0.0, 1.0]),
    );
    let app = App::new(vec![view], None, None);
    Harness::builder()
        .with_size([900.0, 600.0])
        .build_ui_state(|ui, app: &mut App| app.ui(ui), app)
}

#[test]
fn level_slider_changes_the_mesh() {
    let mut h = harness();
    h.run();
    let before = h.state().views[0].scene.n_triangles();
    let rev = h.state().views[0].revision;
    assert!(before > 0);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "level")
        .set_value_accesskit(3.5);
    h.run();
    let v = &h.state().views[0];
    assert_eq!(v.source.as_ref().unwrap().level, 3.5);
    assert!(v.revision > rev, "no re-contour");
    // a bigger ball (radius 1.87 instead of 1.41, still inside the grid): more surface
    assert!(
        v.scene.n_triangles() > before,
        "{} vs {before}",
        v.scene.n_triangles()
    );
}

#[test]
fn drag_orbits_and_reset_restores_the_camera() {
    let mut h = harness();
    h.run();
    assert!(h.state().views[0].camera.is_initial());
    // drag across the scene area with the primary button
    let start = egui::pos2(600.0, 300.0);
    h.input_mut().events.push(egui::Event::PointerMoved(start));
    h.input_mut().events.push(egui::Event::PointerButton {
        pos: start,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: Default::default(),
    });
    h.step();
    for k in 1..=5 {
        let p = start + egui::vec2(15.0 * k as f32, 8.0 * k as f32);
        h.input_mut().events.push(egui::Event::PointerMoved(p));
        h.step();
    }
    let end = start + egui::vec2(75.0, 40.0);
    h.input_mut().events.push(egui::Event::PointerButton {
        pos: end,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Default::default(),
    });
    h.run();
    assert!(
        !h.state().views[0].camera.is_initial(),
        "drag did not orbit"
    );
    h.state_mut().views[0].camera.zoom_by(3.0);
    h.get_by_label("Reset view").click();
    h.run();
    let cam = &h.state().views[0].camera;
    assert!(cam.is_initial(), "reset did not restore the camera");
    assert_eq!(cam.zoom, 1.0);
}
