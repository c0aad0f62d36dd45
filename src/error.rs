//! Error type of the numerical core. The C layer maps [`ErrorKind`] to `vm_status`.

use std::fmt;

/// What went wrong, in the categories the C ABI reports (see `vm_status` in the header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A required pointer was NULL (only produced by the C layer).
    Null,
    /// A value outside its domain (NaN, negative weight, non-increasing times, ...).
    InvalidArgument,
    /// Mesh content problems: non-finite vertex, index out of range, open or inconsistently
    /// oriented surface, zero volume.
    InvalidMesh,
    /// A key pose collides with an obstacle or violates the clearance margin.
    KeyCollision,
    /// No motion satisfying the constraints was found.
    Infeasible,
    /// The progress callback asked to stop.
    Cancelled,
    /// A caller-provided buffer is too small.
    BufferTooSmall,
    /// A method or option that is not built yet.
    Unsupported,
    /// A size the library refuses or cannot allocate.
    Limit,
    /// A bug: a caught panic or a broken internal invariant.
    Internal,
    /// The closest rigid pose to an affine map is (nearly) ambiguous.
    NearMedialAxis,
}

/// An error with a human-readable message naming the argument, index and value at fault.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    /// The category.
    pub kind: ErrorKind,
    /// The message shown to users (through `vm_last_error_message` in C).
    pub message: String,
}

impl Error {
    /// A new error of `kind` with `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }
    /// Shorthand for [`ErrorKind::InvalidArgument`].
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidArgument, message)
    }
    /// Shorthand for [`ErrorKind::InvalidMesh`].
    pub fn mesh(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidMesh, message)
    }
    /// Shorthand for [`ErrorKind::Internal`].
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Internal, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// A number as messages print it: plain (`{}`) for moderate magnitudes, in exponent form
/// (`{:e}`) for `|x| ≥ 1e16` and `0 < |x| < 1e-5`, so that a user's 1e300 reads `1e300`, not
/// as 301 digits (Rust's `{}` of an f64 writes every digit of the integer part).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// [`Num`] of `x`: write `format!("clearance = {}", num(c))` for a value a caller gave.
pub fn num(x: f64) -> Num {
    Num(x)
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Allocate a zeroed `Vec<T>` of `len` elements, failing with [`ErrorKind::Limit`] instead of
/// aborting the process when the allocation cannot be served.
pub fn try_vec<T: Clone>(len: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        Error::new(
            ErrorKind::Limit,
            format!("cannot allocate {len} elements for {what}"),
        )
    })?;
    v.resize(len, value);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_stay_short_at_every_magnitude() {
        for (x, want) in [
            (1e300, "1e300"),
            (-1.5e300, "-1.5e300"),
            (f64::MAX, "1.7976931348623157e308"),
            (1e16, "1e16"),
            (9999999999999998.0, "9999999999999998"),
            (0.5, "0.5"),
            (-2.0, "-2"),
            (1e-5, "0.00001"),
            (9.9e-6, "9.9e-6"),
            (5e-324, "5e-324"),
            (0.0, "0"),
            (-0.0, "-0"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(num(x).to_string(), want, "{x:e}");
        }
        // Never longer than the shortest round-trip digits plus an exponent.
        for k in -320..=308 {
            let x = 1.2345678901234567 * 10f64.powi(k);
            assert!(num(x).to_string().len() <= 24, "{}", num(x));
            assert_eq!(num(x).to_string().parse::<f64>().unwrap(), x);
        }
    }
}
