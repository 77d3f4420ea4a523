//! The one grid check: the coordinates of a volume's axis (contour3d's and image3d's `x`, `y`,
//! `z`) are one value per grid point, finite and strictly increasing. misc3d's Python layer
//! checks with the same messages.

use crate::error::{Error, Result};

/// Checks that `g` (the argument `arg`) is a finite, strictly increasing grid of `n` points.
///
/// # Errors
/// `Error::Shape` when `g` does not have `n` values; `Error::Value` for a value that is not
/// finite or one that is not above its predecessor (the first such one is named).
pub fn check_grid(g: &[f64], n: usize, arg: &'static str) -> Result<()> {
    if g.len() != n {
        return Err(Error::shape(
            arg,
            format!(
                "expected {n} grid points (the volume's extent), got {}",
                g.len()
            ),
        ));
    }
    if let Some(v) = g.iter().find(|v| !v.is_finite()) {
        return Err(Error::value(
            arg,
            format!("grid values must be finite, got {v}"),
        ));
    }
    if let Some(i) = (1..g.len()).find(|&i| g[i] <= g[i - 1]) {
        return Err(Error::value(
            arg,
            format!(
                "grid must be strictly increasing, but element {i} ({}) <= element {} ({})",
                g[i],
                i - 1,
                g[i - 1]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_argument_and_the_element() {
        assert!(check_grid(&[0.0, 1.0, 2.5], 3, "x").is_ok());
        assert!(check_grid(&[7.0], 1, "x").is_ok());
        assert_eq!(
            check_grid(&[0.0, 1.0], 3, "y").unwrap_err().to_string(),
            "y: expected 3 grid points (the volume's extent), got 2"
        );
        assert_eq!(
            check_grid(&[0.0, f64::NAN, 2.0], 3, "z")
                .unwrap_err()
                .to_string(),
            "z: grid values must be finite, got NaN"
        );
        assert_eq!(
            check_grid(&[0.0, f64::INFINITY], 2, "z")
                .unwrap_err()
                .to_string(),
            "z: grid values must be finite, got inf"
        );
        let e = check_grid(&[0.0, 1.0, 1.0, 0.5], 4, "x").unwrap_err();
        assert!(matches!(e, Error::Value { arg: "x", .. }));
        assert_eq!(
            e.to_string(),
            "x: grid must be strictly increasing, but element 2 (1) <= element 1 (1)"
        );
    }
}
