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
