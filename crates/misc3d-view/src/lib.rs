//! misc3d's interactive viewer (egui + wgpu): the scene renderer, the window, headless
//! screenshots, the `misc3d-view` command line and the server that Python's `engine="view"`
//! talks to over a pipe.
//!
//! [`run`] is the one entry point: the cargo binary and Python's `misc3d-view` console script
//! (through the extension module) both call it with the command line.
#![warn(missing_docs)]

pub mod app;
pub mod camera;
pub mod contour;
pub mod loaders;
pub mod npy;
pub mod offscreen;
pub mod protocol;
pub mod renderer;
pub mod scene;
pub mod slices;

use app::{App, View, VolumeSource};
use protocol::{Command, Incoming, Reply};
use std::path::PathBuf;
use std::sync::mpsc;

/// Exit code for bad input (unreadable file, bad arguments).
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code when no window or GPU could be opened.
pub const EXIT_NO_DEVICE: i32 = 3;

const USAGE: &str =
    "usage: misc3d-view [FILE.npy|.ply|.off|.obj|.glb] [--level L] [--color C] [--alpha A]
                   [--bbox] [--title T] [--size WxH] [--screenshot OUT.png] [--offscreen]
       misc3d-view --slices VOL.npy [--overlay VOL2.npy] [--screenshot OUT.png] [...]
                                             (three planes; misc3d-view --slices --help)
       misc3d-view --serve [--offscreen]     (used by misc3d's engine=\"view\")
       misc3d-view --info                    (print the GPU adapter)
       misc3d-view --help | --version
  A volume (.npy) shows its isosurface with a level slider; a mesh file shows the mesh.
  --screenshot renders headless (no display needed) and exits; without a display, use it or
  run under xvfb-run.
  drag: orbit, wheel: zoom, right/middle or shift drag: pan, double click: reset view";

/// The version line of `--version`.
pub fn version_line() -> String {
    format!("misc3d-view {}", env!("CARGO_PKG_VERSION"))
}

/// Whether no display server can be reached (Linux and the BSDs: neither `DISPLAY` nor
/// `WAYLAND_DISPLAY` is set); always false elsewhere.
pub fn no_display() -> bool {
    if cfg!(any(
        target_os = "linux",
        target_os = "freebsd",
        target_os = "openbsd"
    )) {
        let unset = |k: &str| std::env::var_os(k).is_none_or(|v| v.is_empty());
        unset("DISPLAY") && unset("WAYLAND_DISPLAY")
    } else {
        false
    }
}

/// The one line printed when a window is asked for without a display.
pub const NO_DISPLAY: &str = "no display (DISPLAY and WAYLAND_DISPLAY are unset); run headless \
     with --screenshot OUT.png (add --offscreen for --serve), or under xvfb-run";

/// A window-system error as one line without source paths (winit's errors name the file and
/// line of the crate that raised them).
pub fn window_error(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let line = text.lines().next().unwrap_or("").trim();
    let words: Vec<&str> = line
        .split_whitespace()
        .filter(|w| !(w.contains(".rs:") || w.contains("/.cargo/") || w.contains("/rustc/")))
        .collect();
    let out = words.join(" ");
    let out = out.trim_end_matches([' ', ':', ',']);
    let out = out.strip_suffix(" at").unwrap_or(out);
    format!("cannot open a window: {out}")
}

/// Parsed command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Volume or mesh file.
    pub file: Option<PathBuf>,
    /// Isosurface level (volumes).
    pub level: Option<f32>,
    /// Surface colour.
    pub color: [f32; 4],
    /// Write a PNG headless and exit.
    pub screenshot: Option<PathBuf>,
    /// Window / screenshot size.
    pub size: [u32; 2],
    /// Serve Python on stdin/stdout.
    pub serve: bool,
    /// No window (also `MISC3D_VIEW=offscreen`).
    pub offscreen: bool,
    /// Show the bounding box.
    pub bbox: bool,
    /// Window title.
    pub title: String,
    /// Print the adapter and exit.
    pub info: bool,
    /// `--color` was given (mesh files keep their own colours otherwise).
    pub color_set: bool,
    /// `--help`: print the usage to stdout and exit.
    pub help: bool,
    /// `--version`: print the version and exit.
    pub version: bool,
}

/// Parses the command line (without the program name).
pub fn parse_args(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        color: [1.0, 0.0, 0.0, 1.0],
        size: [800, 800],
        title: "misc3d".into(),
        offscreen: std::env::var("MISC3D_VIEW").is_ok_and(|v| v == "offscreen"),
        ..Default::default()
    };
    let mut it = args.iter();
    let num = |v: Option<&String>, what: &str| -> Result<f32, String> {
        let v = v.ok_or_else(|| format!("{what}: missing value"))?;
        v.parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{what}: not a number: {v:?}"))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--level" => o.level = Some(num(it.next(), "--level")?),
            "--alpha" => {
                let x = num(it.next(), "--alpha")?;
                if !(0.0..=1.0).contains(&x) {
                    return Err(format!("--alpha: must lie in [0, 1], got {x}"));
                }
                o.color[3] = x;
            }
            "--color" => {
                let v = it.next().ok_or("--color: missing value")?;
                let c = misc3d_core::color::parse_color(v, "--color").map_err(|e| e.to_string())?;
                o.color = [
                    c[0] as f32,
                    c[1] as f32,
                    c[2] as f32,
                    o.color[3] * c[3] as f32,
                ];
                o.color_set = true;
            }
            "--screenshot" => {
                o.screenshot = Some(PathBuf::from(
                    it.next().ok_or("--screenshot: missing path")?,
                ))
            }
            "--size" => {
                let v = it.next().ok_or("--size: missing WxH")?;
                let parsed = v
                    .split_once(['x', 'X'])
                    .and_then(|(w, h)| Some([w.parse::<u32>().ok()?, h.parse::<u32>().ok()?]));
                match parsed {
                    Some([w, h]) if (1..=16384).contains(&w) && (1..=16384).contains(&h) => {
                        o.size = [w, h]
                    }
                    _ => return Err(format!("--size: expected WxH like 800x600, got {v:?}")),
                }
            }
            "--title" => o.title = it.next().ok_or("--title: missing value")?.clone(),
            "--serve" => o.serve = true,
            "--offscreen" => o.offscreen = true,
            "--bbox" => o.bbox = true,
            "--info" => o.info = true,
            "-h" | "--help" => o.help = true,
            "-V" | "--version" => o.version = true,
            s if s.starts_with('-') => return Err(format!("unknown option {s}\n{USAGE}")),
            s => {
                if o.file.is_some() {
                    return Err(format!("only one file, got a second: {s}"));
                }
                o.file = Some(PathBuf::from(s));
            }
        }
    }
    Ok(o)
}

/// Loads the file of `o` into a view.
pub fn load_view(o: &Options) -> Result<Option<View>, String> {
    let Some(path) = &o.file else { return Ok(None) };
    let title = format!(
        "misc3d-view: {}",
        path.file_name()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default()
    );
    let is_npy = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let mut view = if is_npy {
        let vol = npy::load(path)?;
        View::from_volume(title, VolumeSource::new(vol, o.level, o.color))
    } else {
        let mut s = loaders::load_mesh(path)?;
        if s.n_triangles() == 0 {
            return Err(format!("{}: no triangles", path.display()));
        }
        for m in &mut s.meshes {
            m.alpha = vec![o.color[3]];
            if o.color_set {
                m.color = vec![[o.color[0], o.color[1], o.color[2], 1.0]];
            }
        }
        View::new(title, s)
    };
    view.settings.bbox = o.bbox;
    Ok(Some(view))
}

/// Gives headless runs a private `XDG_RUNTIME_DIR` where none is set: the GPU drivers probe
/// for a Wayland display, and libwayland prints "XDG_RUNTIME_DIR is invalid or not set" when
/// the variable is missing (as on servers and in containers). Called before any thread starts.
fn quiet_headless() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|v| !v.is_empty()) {
        return;
    }
    // one directory per user, kept for the next run (another user's is left alone)
    let user = std::env::var("USER").unwrap_or_else(|_| "user".into());
    let dir = std::env::temp_dir().join(format!("misc3d-xdg-{user}"));
    let made = std::fs::create_dir_all(&dir).is_ok() && {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
        }
        #[cfg(not(unix))]
        {
            true
        }
    };
    if made {
        // edition 2021: set_var is safe; no other thread of this process runs yet
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

/// Runs the viewer with command line `args` (without the program name); returns the exit code.
pub fn run(args: Vec<String>) -> i32 {
    if args.iter().any(|a| a == "--version" || a == "-V") {
        // the workspace's version, as misc3d.__version__ and `python -m misc3d --version`
        println!("misc3d-view {}", env!("CARGO_PKG_VERSION"));
        return 0;
    }
    if args.first().is_some_and(|a| a == "--slices") {
        return slices::run_cli(&args[1..]);
    }
    let o = match parse_args(&args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("misc3d-view: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    if o.help {
        println!("{USAGE}");
        return 0;
    }
    if o.version {
        println!("{}", version_line());
        return 0;
    }
    if o.screenshot.is_some() || o.offscreen || o.info {
        quiet_headless();
    }
    let view = match load_view(&o) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("misc3d-view: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    if o.info {
        return match offscreen::Headless::new() {
            Ok(h) => {
                println!("{}", offscreen::describe(&h.adapter.get_info()));
                0
            }
            Err(e) => {
                eprintln!("misc3d-view: {e}");
                EXIT_NO_DEVICE
            }
        };
    }
    if let Some(out) = &o.screenshot {
        let Some(view) = view else {
            eprintln!("misc3d-view: --screenshot needs a file");
            return EXIT_BAD_INPUT;
        };
        if let Err(e) = check_image_path(out) {
            eprintln!("misc3d-view: --screenshot: {e}");
            return EXIT_BAD_INPUT;
        }
        return match screenshot_file(&view, out, o.size) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("misc3d-view: {e}");
                EXIT_NO_DEVICE
            }
        };
    }
    if o.serve {
        let (inbox, outbox) = spawn_pipe_threads();
        if o.offscreen {
            serve_headless(inbox, outbox);
            return 0;
        }
        if no_display() {
            eprintln!("misc3d-view: {NO_DISPLAY}");
            return EXIT_BAD_INPUT;
        }
        return run_window(&o, view.into_iter().collect(), Some(inbox), Some(outbox));
    }
    let Some(view) = view else {
        eprintln!("misc3d-view: {USAGE}");
        return EXIT_BAD_INPUT;
    };
    if o.offscreen {
        eprintln!("misc3d-view: offscreen without --screenshot or --serve does nothing");
        return EXIT_BAD_INPUT;
    }
    if no_display() {
        eprintln!("misc3d-view: {NO_DISPLAY}");
        return EXIT_BAD_INPUT;
    }
    run_window(&o, vec![view], None, None)
}

/// Renders `view` headless into the PNG `out`.
pub fn screenshot_file(view: &View, out: &std::path::Path, size: [u32; 2]) -> Result<(), String> {
    let h = offscreen::Headless::new()?;
    let img = h.screenshot(&view.scene, &view.camera, &view.settings, size[0], size[1])?;
    save_image(&img, out)
}

/// The picture formats screenshots are written in, by suffix.
pub const SCREENSHOT_TYPES: &str = ".png, .jpg or .jpeg";

/// Checks that `path` names a picture type screenshots can be written in (before anything
/// is rendered or written).
pub fn check_image_path(path: &std::path::Path) -> Result<(), String> {
    image_kind(path).map(|_| ())
}

fn image_kind(path: &std::path::Path) -> Result<bool, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "png" => Ok(false),
        "jpg" | "jpeg" => Ok(true),
        _ => Err(format!(
            "cannot write {}: unsupported picture type {:?} (expected {SCREENSHOT_TYPES})",
            path.display(),
            ext
        )),
    }
}

/// Writes `img` to `path` as PNG, or as JPEG (quality 92, composited over white: JPEG has no
/// alpha) for `.jpg`/`.jpeg`. The picture is encoded in memory and written whole or not at
/// all ([`misc3d_core::atomic`]): a failure leaves the previous file, or none, and no
/// temporary file; an unsupported suffix is refused before the disk is touched.
pub fn save_image(img: &image::RgbaImage, path: &std::path::Path) -> Result<(), String> {
    use image::ImageEncoder;
    let jpeg = image_kind(path)?;
    let mut bytes = Vec::new();
    let (w, h) = img.dimensions();
    let r = if jpeg {
        let rgb: Vec<u8> = img
            .pixels()
            .flat_map(|p| {
                let a = u32::from(p.0[3]);
                let over = |c: u8| ((u32::from(c) * a + 255 * (255 - a) + 127) / 255) as u8;
                [over(p.0[0]), over(p.0[1]), over(p.0[2])]
            })
            .collect();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 92).write_image(
            &rgb,
            w,
            h,
            image::ExtendedColorType::Rgb8,
        )
    } else {
        image::codecs::png::PngEncoder::new(&mut bytes).write_image(
            img.as_raw(),
            w,
            h,
            image::ExtendedColorType::Rgba8,
        )
    };
    r.map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    misc3d_core::atomic::write_bytes(path, &bytes).map_err(|e| match e {
        misc3d_core::Error::Io(m) => m.trim_start_matches("path: ").to_string(),
        other => other.to_string(),
    })
}

/// Opens the window (blocks until it is closed).
pub fn run_window(
    o: &Options,
    views: Vec<View>,
    inbox: Option<mpsc::Receiver<Incoming>>,
    outbox: Option<mpsc::Sender<Reply>>,
) -> i32 {
    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([o.size[0] as f32 + 220.0, o.size[1] as f32])
            .with_title(o.title.clone()),
        ..Default::default()
    };
    // the renderer's fast opaque path needs PRIMITIVE_INDEX: ask for it where the adapter has it
    if let egui_wgpu::WgpuSetup::CreateNew(c) = &mut options.wgpu_options.wgpu_setup {
        let prev = c.device_descriptor.clone();
        c.device_descriptor = std::sync::Arc::new(move |a| {
            let mut d = prev(a);
            d.required_features |= a.features() & egui_wgpu::wgpu::Features::PRIMITIVE_INDEX;
            d
        });
    }
    let r = eframe::run_native(
        &o.title,
        options,
        Box::new(move |cc| {
            let app =
                App::new(views, inbox, outbox).with_render_state(cc.wgpu_render_state.clone());
            Ok(Box::new(app))
        }),
    );
    match r {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("misc3d-view: {}", window_error(&e));
            EXIT_NO_DEVICE
        }
    }
}

/// Starts the stdin reader and stdout writer threads of `--serve`.
fn spawn_pipe_threads() -> (mpsc::Receiver<Incoming>, mpsc::Sender<Reply>) {
    let (tx, rx) = mpsc::channel::<Incoming>();
    let (rtx, rrx) = mpsc::channel::<Reply>();
    std::thread::spawn(move || {
        let mut stdin = std::io::stdin().lock();
        loop {
            match protocol::read_frame(&mut stdin) {
                Ok(Some(f)) => {
                    if tx.send(protocol::decode(&f)).is_err() {
                        break;
                    }
                }
                // the other side is gone: close
                Ok(None) | Err(_) => {
                    let _ = tx.send(Ok(Command::Close));
                    break;
                }
            }
        }
    });
    std::thread::spawn(move || {
        let mut out = std::io::stdout().lock();
        for r in rrx {
            if protocol::write_reply(&mut out, &r).is_err() {
                break;
            }
        }
    });
    (rx, rtx)
}

/// The `--serve --offscreen` loop: same commands, no window.
pub fn serve_headless(inbox: mpsc::Receiver<Incoming>, outbox: mpsc::Sender<Reply>) {
    let gpu = offscreen::Headless::new();
    let mut views: Vec<View> = Vec::new();
    let mut slices: Option<app::SlicesView> = None;
    for cmd in inbox {
        let (reply, stop) = match cmd {
            Err(e) => (Reply::Err(e), false),
            Ok(Command::Close) => (Reply::Ok("closing".into()), true),
            Ok(Command::Info) => (
                match &gpu {
                    Ok(h) => Reply::Ok(offscreen::describe(&h.adapter.get_info())),
                    Err(e) => Reply::Err(e.clone()),
                },
                false,
            ),
            Ok(Command::Slices(r)) => match app::SlicesView::new(*r) {
                Ok(s) => {
                    slices = Some(s);
                    (Reply::Ok("slices".into()), false)
                }
                Err(e) => (Reply::Err(e), false),
            },
            Ok(Command::Scene {
                add,
                scene,
                settings,
                view,
            }) => {
                slices = None;
                app::apply_scene(&mut views, add, scene, settings, view);
                (
                    Reply::Ok(format!(
                        "{} triangles",
                        views.last().map_or(0, |v| v.scene.n_triangles())
                    )),
                    false,
                )
            }
            Ok(Command::Screenshot {
                path,
                width,
                height,
            }) => {
                let r = match (&gpu, views.last()) {
                    _ if slices.is_some() => slices.as_ref().map_or(Err(String::new()), |s| {
                        s.picture().and_then(|img| {
                            save_image(&img, std::path::Path::new(&path))
                                .map_err(|e| format!("screenshot: {e}"))
                        })
                    }),
                    (Err(e), _) => Err(e.clone()),
                    (_, None) => Err("screenshot: no scene".to_string()),
                    (Ok(h), Some(v)) => h
                        .screenshot(&v.scene, &v.camera, &v.settings, width, height)
                        .and_then(|img| {
                            save_image(&img, std::path::Path::new(&path))
                                .map_err(|e| format!("screenshot: {e}"))
                        }),
                };
                (
                    match r {
                        Ok(()) => Reply::Ok(path),
                        Err(e) => Reply::Err(e),
                    },
                    false,
                )
            }
        };
        let _ = outbox.send(reply);
        if stop {
            break;
        }
    }
    // let the writer flush the last reply
    drop(outbox);
    std::thread::sleep(std::time::Duration::from_millis(50));
}
