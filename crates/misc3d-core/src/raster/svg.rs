//! Vector output of a [`Picture`]: the depth-sorted, lit triangles (misc3d's painter's order:
//! mean z ascending, ties in scene order) as SVG paths. Opaque triangles are stroked in their
//! fill colour so no background shows through shared edges; translucent ones are not stroked
//! (a stroke would show as a darker mesh, misc3d's defect).

use super::{Picture, RasterOptions};
use std::fmt::Write;

enum Item {
    Face(usize, usize),
    Point(usize, usize),
}

fn hex(c: [u8; 4]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn opacity(c: [u8; 4]) -> String {
    if c[3] == 255 {
        String::new()
    } else {
        format!(" fill-opacity=\"{:.4}\"", f64::from(c[3]) / 255.0)
    }
}

/// Writes `pic` as an SVG document of `opts.width × opts.height` pixels.
pub fn to_svg(pic: &Picture, opts: &RasterOptions) -> String {
    let fr = opts.framing;
    let mut items: Vec<(f64, Item)> = Vec::with_capacity(pic.n_triangles());
    for (li, l) in pic.tris.iter().enumerate() {
        for (fi, z) in l.zmeans().iter().enumerate() {
            if !z.is_nan() {
                items.push((*z, Item::Face(li, fi)));
            }
        }
    }
    for (li, l) in pic.points.iter().enumerate() {
        for (pi, z) in l.z.iter().enumerate() {
            if !z.is_nan() {
                items.push((*z, Item::Point(li, pi)));
            }
        }
    }
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (w, h) = (opts.width, opts.height);
    let mut s = String::with_capacity(items.len() * 90 + 256);
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
    );
    let bg = opts.background;
    if bg[3] > 0 {
        let _ = writeln!(
            s,
            "<rect width=\"{w}\" height=\"{h}\" fill=\"{}\"{}/>",
            hex(bg),
            opacity(bg)
        );
    }
    let lw = opts.line_width;
    let _ = writeln!(s, "<g stroke-linejoin=\"round\" stroke-width=\"{lw:.3}\">");
    for (_, it) in &items {
        match *it {
            Item::Face(li, fi) => {
                let l = &pic.tris[li];
                let f = l.faces[fi];
                let p: Vec<[f64; 2]> = f
                    .iter()
                    .map(|&k| {
                        let v = l.verts[k as usize];
                        fr.px(v[0], v[1])
                    })
                    .collect();
                if p.iter().flatten().any(|x| !x.is_finite()) {
                    continue;
                }
                let d = format!(
                    "M{:.2} {:.2}L{:.2} {:.2}L{:.2} {:.2}Z",
                    p[0][0], p[0][1], p[1][0], p[1][1], p[2][0], p[2][1]
                );
                let mesh = l
                    .mesh
                    .as_ref()
                    .map(|m| if m.len() == 1 { m[0] } else { m[fi] });
                match (&l.fill, mesh) {
                    (Some(fill), m) => {
                        let c = fill[fi];
                        if c[3] == 0 && m.is_none() {
                            continue;
                        }
                        let stroke = match m {
                            Some(mc) => format!(
                                " stroke=\"{}\"{}",
                                hex(mc),
                                if mc[3] == 255 {
                                    String::new()
                                } else {
                                    format!(" stroke-opacity=\"{:.4}\"", f64::from(mc[3]) / 255.0)
                                }
                            ),
                            None if c[3] == 255 => format!(" stroke=\"{}\"", hex(c)),
                            None => String::new(),
                        };
                        let _ = writeln!(
                            s,
                            "<path d=\"{d}\" fill=\"{}\"{}{stroke}/>",
                            hex(c),
                            opacity(c)
                        );
                    }
                    (None, Some(mc)) => {
                        let op = if mc[3] == 255 {
                            String::new()
                        } else {
                            format!(" stroke-opacity=\"{:.4}\"", f64::from(mc[3]) / 255.0)
                        };
                        let _ = writeln!(
                            s,
                            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\"{op}/>",
                            hex(mc)
                        );
                    }
                    (None, None) => {}
                }
            }
            Item::Point(li, pi) => {
                let l = &pic.points[li];
                let v = l.pos[pi];
                let p = fr.px(v[0], v[1]);
                if !(p[0].is_finite() && p[1].is_finite()) {
                    continue;
                }
                let c = if l.colors.len() == 1 {
                    l.colors[0]
                } else {
                    l.colors[pi]
                };
                let r = if l.round {
                    let r = if l.radius.len() == 1 {
                        l.radius[0]
                    } else {
                        l.radius[pi]
                    };
                    (r * fr.s).max(0.5 * lw.max(1.0))
                } else {
                    1.5 * lw.max(1.0)
                };
                let _ = writeln!(
                    s,
                    "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{r:.2}\" fill=\"{}\"{}/>",
                    p[0],
                    p[1],
                    hex(c),
                    opacity(c)
                );
            }
        }
    }
    s.push_str("</g>\n</svg>\n");
    s
}
