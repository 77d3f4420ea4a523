//! `misc3d-view --slices`: the command line decoded into the pipe's `SlicesRequest`, shown by
//! the same code as Python's `slices3d(engine="view")` (`app::SlicesView` in an `app::App`).

use misc3d_core::color;
use misc3d_core::volume::{self as vol, ColorScale, Layout};

use super::{SlicesOptions, VolumeData};

/// Usage of `misc3d-view --slices`.
pub const SLICES_USAGE: &str =
    "usage: misc3d-view --slices VOL.npy [--overlay VOL2.npy] [--rlim1 LO,HI]
         [--rlim2 LO,HI] [--col1 C,C,...] [--col2 C,C,...] [--alpha A] [--no-cross]
         [--layout counterclockwise|clockwise] [--spacing DX,DY,DZ] [--scale S]
         [--index I,J,K[,T]] [--title T] [--bg C] [--unlink] [--screenshot OUT.png]
  sliders move the planes; click or drag on a plane to move the point";

fn numbers(v: Option<&String>, what: &str, n: &[usize]) -> Result<Vec<f64>, String> {
    let v = v.ok_or_else(|| format!("{what}: missing value"))?;
    let out: Vec<f64> = v
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{what}: expected comma-separated numbers, got {v:?}"))?;
    if !n.contains(&out.len()) {
        return Err(format!("{what}: expected {n:?} numbers, got {}", out.len()));
    }
    Ok(out)
}

fn colours(v: Option<&String>, what: &'static str) -> Result<Vec<[f64; 4]>, String> {
    let v = v.ok_or_else(|| format!("{what}: missing value"))?;
    v.split(',')
        .map(|c| color::parse_color(c.trim(), what).map_err(|e| e.to_string()))
        .collect()
}

fn load_npy(path: &std::path::Path) -> Result<VolumeData, String> {
    let v = crate::npy::load(path)?;
    VolumeData::new(v.data, v.dims, v.frames, v.frames > 1)
}

/// Parses the `--slices` command line (without `--slices`) into the request the pipe's
/// `SLICES` decodes into, and the window's title.
///
/// # Errors
/// A message for bad arguments or unreadable files.
pub fn request_from_args(
    args: &[String],
) -> Result<(crate::protocol::SlicesRequest, String), String> {
    let mut it = args.iter();
    let file = it.next().ok_or(SLICES_USAGE)?;
    if file.starts_with('-') {
        return Err(SLICES_USAGE.into());
    }
    let mut overlay = None;
    let (mut rlim1, mut rlim2) = (None, None);
    let (mut col1, mut col2) = (None, None);
    let mut unlink = false;
    let mut o = SlicesOptions::defaults(&VolumeData::new(vec![0.0], [1, 1, 1], 1, false)?, "")?;
    o.style.main = "Three Planes View".into();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--overlay" => overlay = Some(it.next().ok_or("--overlay: missing path")?.clone()),
            "--rlim1" => rlim1 = Some(numbers(it.next(), "--rlim1", &[2])?),
            "--rlim2" => rlim2 = Some(numbers(it.next(), "--rlim2", &[2])?),
            "--col1" => col1 = Some(colours(it.next(), "col1")?),
            "--col2" => col2 = Some(colours(it.next(), "col2")?),
            "--alpha" => {
                let x = numbers(it.next(), "--alpha", &[1])?[0];
                if !(0.0..=1.0).contains(&x) {
                    return Err(format!("--alpha: must lie in [0, 1], got {x}"));
                }
                o.style.alpha = x;
            }
            "--no-cross" => o.style.cross = false,
            "--layout" => {
                let l = it.next().ok_or("--layout: missing value")?;
                o.style.layout = Layout::parse(l).map_err(|e| e.to_string())?;
            }
            "--spacing" => {
                let s = numbers(it.next(), "--spacing", &[3])?;
                if s.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                    return Err(format!("--spacing: expected positive numbers, got {s:?}"));
                }
                o.style.spacing = [s[0], s[1], s[2]];
            }
            "--scale" => {
                let x = numbers(it.next(), "--scale", &[1])?[0];
                if !(x.is_finite() && x > 0.0) {
                    return Err(format!("--scale: expected a positive number, got {x}"));
                }
                // slices3d's scale: the picture (and the panel) is 800 * scale wide
                o.style.width = (800.0 * x).round().clamp(16.0, 8192.0) as u32;
            }
            "--index" => {
                let i = numbers(it.next(), "--index", &[3, 4])?;
                if i.iter().any(|x| *x < 0.0 || x.fract() != 0.0) {
                    return Err(format!(
                        "--index: expected non-negative integers, got {i:?}"
                    ));
                }
                o.index = Some([
                    i[0] as usize,
                    i[1] as usize,
                    i[2] as usize,
                    *i.get(3).unwrap_or(&0.0) as usize,
                ]);
            }
            "--title" => o.style.main = it.next().ok_or("--title: missing value")?.clone(),
            "--bg" => o.style.bg = colours(it.next(), "col1")?[0],
            "--unlink" => unlink = true,
            _ => return Err(format!("unknown option {a}\n{SLICES_USAGE}")),
        }
    }
    let vol1 = load_npy(std::path::Path::new(file))?;
    let vol2 = overlay
        .as_ref()
        .map(|p| load_npy(std::path::Path::new(p)))
        .transpose()?;
    if unlink {
        // Python hands the volumes over in temporary files: they are in memory now
        let _ = std::fs::remove_file(file);
        if let Some(p) = &overlay {
            let _ = std::fs::remove_file(p);
        }
    }
    let base = SlicesOptions::defaults(&vol1, "")?;
    let lim1 = match rlim1 {
        Some(l) => vol::resolve_limits((l[0], l[1]), &vol1, "rlim1").map_err(|e| e.to_string())?,
        None => vol::resolve_limits((f64::NEG_INFINITY, f64::INFINITY), &vol1, "rlim1")
            .map_err(|e| e.to_string())?,
    };
    let c1 = col1.unwrap_or(base.style.scale1.colors);
    o.style.scale1 = ColorScale::new(c1, lim1, "rlim1").map_err(|e| e.to_string())?;
    if let Some(v2) = &vol2 {
        let l = rlim2.unwrap_or(vec![f64::NEG_INFINITY, f64::INFINITY]);
        let lim2 = vol::resolve_limits((l[0], l[1]), v2, "rlim2").map_err(|e| e.to_string())?;
        let c2 = match col2 {
            Some(c) => c,
            None => color::heat_colors(256, None)
                .iter()
                .map(|c| color::parse_color(c, "col2"))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| e.to_string())?,
        };
        o.style.scale2 = Some(ColorScale::new(c2, lim2, "rlim2").map_err(|e| e.to_string())?);
    }
    let title = format!(
        "misc3d-view: {}",
        std::path::Path::new(file)
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    );
    let request = crate::protocol::SlicesRequest::new(vol1, vol2, o.style, o.index)?;
    Ok((request, title))
}

/// The panel of the `--slices` command line (what the window shows), and the title.
///
/// # Errors
/// As [`request_from_args`], and for a starting point outside the volume.
pub fn panel_from_args(args: &[String]) -> Result<(crate::app::SlicesView, String), String> {
    let (request, title) = request_from_args(args)?;
    Ok((crate::app::SlicesView::new(request)?, title))
}

/// Runs `misc3d-view --slices ...` (the arguments after `--slices`); returns the exit code.
pub fn run_cli(args: &[String]) -> i32 {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{SLICES_USAGE}");
        return 0;
    }
    // --screenshot OUT.png: the software picture of the starting point, headless
    let mut rest: Vec<String> = Vec::with_capacity(args.len());
    let mut shot: Option<std::path::PathBuf> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--screenshot" {
            match it.next() {
                Some(p) => shot = Some(p.into()),
                None => {
                    eprintln!("misc3d-view: --screenshot: missing path");
                    return crate::EXIT_BAD_INPUT;
                }
            }
        } else {
            rest.push(a.clone());
        }
    }
    let (view, title) = match panel_from_args(&rest) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("misc3d-view: {e}");
            return crate::EXIT_BAD_INPUT;
        }
    };
    if let Some(out) = shot {
        // as the pipe's SCREENSHOT of a slices panel: the software picture
        return match view.picture().and_then(|img| crate::save_image(&img, &out)) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("misc3d-view: {e}");
                crate::EXIT_BAD_INPUT
            }
        };
    }
    if crate::no_display() {
        eprintln!("misc3d-view: {}", crate::NO_DISPLAY);
        return crate::EXIT_BAD_INPUT;
    }
    let w = 800.0 * view.panel.opts.scale + 40.0;
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([w, w * 1.2])
            .with_title(title.clone()),
        ..Default::default()
    };
    let mut app = crate::app::App::new(Vec::new(), None, None);
    app.slices = Some(view);
    app.mode = crate::app::Mode::Slices;
    match eframe::run_native(
        &title,
        options,
        Box::new(move |cc| {
            Ok(Box::new(
                app.with_render_state(cc.wgpu_render_state.clone()),
            ))
        }),
    ) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("misc3d-view: {}", crate::window_error(&e));
            crate::EXIT_NO_DEVICE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line() {
        let dir = std::env::temp_dir().join(format!("misc3d-slices-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("v.npy");
        // a (2, 3, 4) float32 C-order .npy: value = 12 i + 4 j + k
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        let mut hdr = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }".to_string();
        while !(10 + hdr.len() + 1).is_multiple_of(64) {
            hdr.push(' ');
        }
        hdr.push('\n');
        b.extend_from_slice(&(hdr.len() as u16).to_le_bytes());
        b.extend_from_slice(hdr.as_bytes());
        for x in 0..24 {
            b.extend_from_slice(&(x as f32).to_le_bytes());
        }
        std::fs::write(&f, &b).unwrap();
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let path = f.to_string_lossy().into_owned();
        let (v, _) = panel_from_args(&s(&[
            &path,
            "--index",
            "1,2,3",
            "--layout",
            "cl",
            "--title",
            "T",
            "--col1",
            "black,white",
            "--rlim1",
            "0,23",
            "--spacing",
            "1,1,2",
        ]))
        .unwrap();
        let p = &v.panel;
        assert_eq!(p.index(), [1, 2, 3, 0]);
        assert!(p.describe([1, 2, 3]).contains("vol1 = 23"));
        assert_eq!(p.opts.style.layout, Layout::Clockwise);
        assert_eq!(p.opts.style.scale1.colors.len(), 2);
        let refused = |a: &[&str]| panel_from_args(&s(a)).err().expect("refused");
        assert!(refused(&[&path, "--alpha", "2"]).contains("--alpha"));
        assert!(refused(&[&path, "--index", "2,0,0"]).contains("index"));
        assert!(panel_from_args(&s(&[&path, "--bogus"])).is_err());
        let (_, _) = panel_from_args(&s(&[&path, "--unlink"])).unwrap();
        assert!(!f.exists(), "--unlink removes the handed-over file");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
