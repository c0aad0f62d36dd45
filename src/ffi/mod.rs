//! The C ABI. Every exported function is wrapped in `guard`, which clears the thread's last
//! error, catches panics (turning them into `VM_ERR_INTERNAL`) and records the message of a
//! failed call. This module and its children are the only places with `unsafe`.
//!
//! Conventions (see the header's preamble): fallible calls return `vm_status`; out-handles are
//! set to NULL on entry and written only on success (every constructor goes through
//! `new_handle`); enums arrive as `int32_t` and unknown values are `VM_ERR_INVALID_ARGUMENT`;
//! growing structs start with `struct_size`.

#![allow(non_camel_case_types)]
// The pointer contract of every exported function is stated once in the header's preamble
// and per argument in each doc comment (which cbindgen copies into the header); a Rust-style
// "# Safety" section on each would repeat it.
#![allow(clippy::missing_safety_doc)]

mod body;
mod config;
mod files;
mod motion;
mod path;
mod scene;
mod scene_file;
mod surface;

use std::cell::{Cell, RefCell};
use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;

use crate::error::{Error, ErrorKind};

pub use body::*;
pub use config::*;
pub use files::*;
pub use motion::*;
pub use path::*;
pub use scene::*;
pub use scene_file::*;
pub use surface::*;

/// Status code returned by every fallible call. Values are append-only.
pub type vm_status = i32;

/// Success.
pub const VM_OK: vm_status = 0;
/// A required pointer argument was NULL.
pub const VM_ERR_NULL: vm_status = 1;
/// An argument value is outside its domain (NaN, negative, non-increasing times, bad enum...).
pub const VM_ERR_INVALID_ARGUMENT: vm_status = 2;
/// Mesh content problem: non-finite vertex, index out of range, open or inconsistently
/// oriented surface, components nested with the same orientation, zero volume.
pub const VM_ERR_INVALID_MESH: vm_status = 3;
/// A key pose penetrates an obstacle or violates the clearance margin.
pub const VM_ERR_KEY_COLLISION: vm_status = 4;
/// No motion satisfying the constraints was found; no motion is returned.
pub const VM_ERR_INFEASIBLE: vm_status = 5;
/// The progress callback returned non-zero.
pub const VM_ERR_CANCELLED: vm_status = 6;
/// An output buffer's capacity is smaller than the number of items.
pub const VM_ERR_BUFFER_TOO_SMALL: vm_status = 7;
/// A method or option that is not built yet.
pub const VM_ERR_UNSUPPORTED: vm_status = 8;
/// A size the library refuses or cannot allocate.
pub const VM_ERR_LIMIT: vm_status = 9;
/// An internal error (a caught panic or a broken invariant): please report it.
pub const VM_ERR_INTERNAL: vm_status = 10;
/// The closest rigid pose to an affine map is (nearly) not unique: the map lies near the
/// medial axis of the rigid poses (`vm_body_project`).
pub const VM_ERR_NEAR_MEDIAL_AXIS: vm_status = 11;

/// ABI version: bumped when a signature or an existing struct field changes.
pub const VM_ABI_VERSION: u32 = 1;
/// Library major version (matches Cargo.toml).
pub const VM_VERSION_MAJOR: u32 = 0;
/// Library minor version.
pub const VM_VERSION_MINOR: u32 = 1;
/// Library patch version.
pub const VM_VERSION_PATCH: u32 = 0;
/// `MAJOR * 10000 + MINOR * 100 + PATCH`.
pub const VM_VERSION_NUMBER: u32 =
    VM_VERSION_MAJOR * 10000 + VM_VERSION_MINOR * 100 + VM_VERSION_PATCH;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
    static IN_GUARD: Cell<u32> = const { Cell::new(0) };
}

static HOOK: Once = Once::new();

/// Installs (once per process) a panic hook that stays silent for panics inside a varmotion
/// call and defers to the previous hook for everything else.
fn install_panic_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_GUARD.with(|g| g.get()) == 0 {
                previous(info);
            }
        }));
    });
}

fn set_last_error(message: &str) {
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

fn status_of(kind: ErrorKind) -> vm_status {
    match kind {
        ErrorKind::Null => VM_ERR_NULL,
        ErrorKind::InvalidArgument => VM_ERR_INVALID_ARGUMENT,
        ErrorKind::InvalidMesh => VM_ERR_INVALID_MESH,
        ErrorKind::KeyCollision => VM_ERR_KEY_COLLISION,
        ErrorKind::Infeasible => VM_ERR_INFEASIBLE,
        ErrorKind::Cancelled => VM_ERR_CANCELLED,
        ErrorKind::BufferTooSmall => VM_ERR_BUFFER_TOO_SMALL,
        ErrorKind::Unsupported => VM_ERR_UNSUPPORTED,
        ErrorKind::Limit => VM_ERR_LIMIT,
        ErrorKind::Internal => VM_ERR_INTERNAL,
        ErrorKind::NearMedialAxis => VM_ERR_NEAR_MEDIAL_AXIS,
    }
}

fn clear_last_error() {
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::default());
}

/// Runs the body of an exported function: clears the last error, catches panics, records
/// the message of a failure and returns its status. A success clears the message again when
/// it returns: library calls made from inside it (a progress or surface callback calling
/// `vm_` functions that fail) must not leave their messages behind a `VM_OK`.
pub(crate) fn guard<F: FnOnce() -> Result<(), Error>>(f: F) -> vm_status {
    install_panic_hook();
    clear_last_error();
    IN_GUARD.with(|g| g.set(g.get() + 1));
    let result = catch_unwind(AssertUnwindSafe(f));
    IN_GUARD.with(|g| g.set(g.get() - 1));
    match result {
        Ok(Ok(())) => {
            clear_last_error();
            VM_OK
        }
        Ok(Err(e)) => {
            set_last_error(&e.message);
            status_of(e.kind)
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            set_last_error(&format!(
                "internal error (caught panic: {what}); please report this as a bug"
            ));
            VM_ERR_INTERNAL
        }
    }
}

/// Runs a `void` function body (a `_free`) with panics caught and ignored.
pub(crate) fn guard_void<F: FnOnce()>(f: F) {
    install_panic_hook();
    IN_GUARD.with(|g| g.set(g.get() + 1));
    let _ = catch_unwind(AssertUnwindSafe(f));
    IN_GUARD.with(|g| g.set(g.get() - 1));
}

pub(crate) fn null_error(name: &str) -> Error {
    Error::new(ErrorKind::Null, format!("{name} is NULL"))
}

/// Borrows `len` elements at `ptr` as a slice, checking NULL, alignment and size.
///
/// # Safety
/// When `ptr` is non-NULL it must point to `len` initialised elements that stay valid and
/// unmodified for `'a`.
pub(crate) unsafe fn slice_arg<'a, T>(
    ptr: *const T,
    len: usize,
    name: &str,
) -> Result<&'a [T], Error> {
    if ptr.is_null() {
        return Err(null_error(name));
    }
    if !(ptr as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(Error::invalid(format!(
            "{name} is not aligned for its element type"
        )));
    }
    if len
        .checked_mul(std::mem::size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(Error::invalid(format!(
            "{name}: count {len} is too large (size overflows)"
        )));
    }
    if len == 0 {
        return Ok(&[]);
    }
    // SAFETY: non-NULL, aligned, size within isize::MAX (checked above); validity for `len`
    // elements is the caller's contract, documented in the header.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// Borrows a mutable output slice, with the same checks as [`slice_arg`].
///
/// # Safety
/// When `ptr` is non-NULL it must point to `len` writable elements, not aliased for `'a`.
pub(crate) unsafe fn slice_out<'a, T>(
    ptr: *mut T,
    len: usize,
    name: &str,
) -> Result<&'a mut [T], Error> {
    if ptr.is_null() {
        return Err(null_error(name));
    }
    if !(ptr as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(Error::invalid(format!(
            "{name} is not aligned for its element type"
        )));
    }
    if len
        .checked_mul(std::mem::size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(Error::invalid(format!(
            "{name}: capacity {len} is too large (size overflows)"
        )));
    }
    if len == 0 {
        return Ok(&mut []);
    }
    // SAFETY: as in `slice_arg`; writability and exclusivity are the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// Writes one value through an out-pointer, failing with `VM_ERR_NULL` on NULL.
///
/// # Safety
/// A non-NULL `out` must be valid for writing one `T`.
pub(crate) unsafe fn write_out<T>(out: *mut T, value: T, name: &str) -> Result<(), Error> {
    if out.is_null() {
        return Err(null_error(name));
    }
    // SAFETY: non-NULL; writability is the caller's contract (documented in the header).
    unsafe { out.write(value) };
    Ok(())
}

/// Copies `count` items produced by `item(i)` into the caller's buffer `(out, capacity)`:
/// `VM_ERR_NULL` when `out` is NULL, `VM_ERR_BUFFER_TOO_SMALL` (nothing written) when
/// `capacity < count`.
///
/// # Safety
/// A non-NULL `out` must be valid for writing `capacity` elements.
pub(crate) unsafe fn copy_to_buffer<T>(
    out: *mut T,
    capacity: usize,
    count: usize,
    what: &str,
    item: impl Fn(usize) -> T,
) -> Result<(), Error> {
    // SAFETY: forwarded contract: `capacity` writable elements behind a non-NULL `out`.
    let o = unsafe { slice_out(out, capacity, "out")? };
    if capacity < count {
        return Err(Error::new(
            ErrorKind::BufferTooSmall,
            format!(
                "{what}: capacity {capacity} is smaller than the {count} items (query the count first)"
            ),
        ));
    }
    for (i, slot) in o.iter_mut().take(count).enumerate() {
        *slot = item(i);
    }
    Ok(())
}

/// Copies the poses given as rotations `q` and translations `t` (`q.len()` of them) into the
/// caller's `vm_pose` buffer, as [`copy_to_buffer`] (`what` names them in the message).
///
/// # Safety
/// As for [`copy_to_buffer`].
pub(crate) unsafe fn copy_poses(
    out: *mut vm_pose,
    capacity: usize,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
    what: &str,
) -> Result<(), Error> {
    // SAFETY: forwarded contract: `capacity` writable poses behind a non-NULL `out`.
    unsafe {
        copy_to_buffer(out, capacity, q.len(), what, |i| vm_pose {
            rotation: q[i],
            translation: t[i],
        })
    }
}

/// Borrows a handle, failing with `VM_ERR_NULL` on NULL.
///
/// # Safety
/// A non-NULL `ptr` must come from the matching varmotion constructor and not be freed.
pub(crate) unsafe fn handle<'a, T>(ptr: *const T, name: &str) -> Result<&'a T, Error> {
    // SAFETY: the caller passes a live handle created by this library (header contract).
    unsafe { ptr.as_ref() }.ok_or_else(|| null_error(name))
}

/// Borrows a handle mutably, failing with `VM_ERR_NULL` on NULL.
///
/// # Safety
/// A non-NULL `ptr` must come from the matching constructor, not be freed, and not be used
/// concurrently.
pub(crate) unsafe fn handle_mut<'a, T>(ptr: *mut T, name: &str) -> Result<&'a mut T, Error> {
    // SAFETY: as in `handle`, plus exclusive access (header: non-const handles need it).
    unsafe { ptr.as_mut() }.ok_or_else(|| null_error(name))
}

/// Runs the body of a constructor (any function with an out-handle) inside [`guard`]: a NULL
/// `out` is `VM_ERR_NULL` ("`name` is NULL") before anything else is looked at; otherwise
/// `*out` is set to NULL, `build` runs, and only when it succeeds is the boxed value written
/// to `*out` (the caller releases it with the matching `_free`). On an error or a caught
/// panic `*out` stays NULL and the message is the thread's last error, as for every call.
///
/// # Safety
/// A non-NULL `out` must be valid for writing one pointer.
pub(crate) unsafe fn new_handle<T>(
    out: *mut *mut T,
    name: &str,
    build: impl FnOnce() -> Result<T, Error>,
) -> vm_status {
    guard(|| {
        if out.is_null() {
            return Err(null_error(name));
        }
        // SAFETY: non-NULL; writable by the caller's contract (the header's).
        unsafe { out.write(std::ptr::null_mut()) };
        let value = build()?;
        // SAFETY: as above.
        unsafe { out.write(Box::into_raw(Box::new(value))) };
        Ok(())
    })
}

/// Copies the first `struct_size` bytes (rounded down to whole fields, given by `field_ends`)
/// of `value` to `out`, and sets `out->struct_size` to the number of bytes written.
///
/// # Safety
/// `out` must be valid for reading its leading `u32` and for writing the `struct_size` bytes
/// that the caller declared.
pub(crate) unsafe fn write_sized<T: Copy>(
    out: *mut T,
    value: &T,
    field_ends: &[usize],
    name: &str,
) -> Result<(), Error> {
    if out.is_null() {
        return Err(null_error(name));
    }
    if !(out as usize).is_multiple_of(std::mem::align_of::<u32>()) {
        return Err(Error::invalid(format!("{name} is not aligned")));
    }
    // SAFETY: non-NULL, aligned; the caller owns at least the leading u32 (struct_size).
    let declared = unsafe { (out as *const u32).read() } as usize;
    if declared < std::mem::size_of::<u32>() {
        return Err(Error::invalid(format!(
            "{name}->struct_size = {declared}: set it to sizeof the struct"
        )));
    }
    let n = field_ends
        .iter()
        .copied()
        .filter(|&e| e <= declared.min(std::mem::size_of::<T>()))
        .max()
        .unwrap_or(std::mem::size_of::<u32>());
    // SAFETY: `value` is a valid T, `out` is writable for `declared ≥ n` bytes by contract;
    // the regions cannot overlap (value is a local owned by the library).
    unsafe {
        std::ptr::copy_nonoverlapping(value as *const T as *const u8, out as *mut u8, n);
        (out as *mut u32).write(n as u32);
    }
    Ok(())
}

/// The ABI version this library implements (`VM_ABI_VERSION` of its header).
#[unsafe(no_mangle)]
pub extern "C" fn vm_abi_version() -> u32 {
    VM_ABI_VERSION
}

/// The library version as a static NUL-terminated string, e.g. "0.1.0". Never NULL; owned by
/// the library.
#[unsafe(no_mangle)]
pub extern "C" fn vm_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// A human-readable message for the last failed call on the calling thread, or "" when the
/// last call succeeded (also when a callback that ran during it, such as a progress callback,
/// made library calls that failed). Never NULL. The string is owned by the library and stays valid until
/// the next `vm_` call on the same thread.
#[unsafe(no_mangle)]
pub extern "C" fn vm_last_error_message() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The name of a status value ("VM_OK", "VM_ERR_NULL", ...), or "VM_ERR_UNKNOWN" for values
/// this library does not define. Never NULL; static storage.
#[unsafe(no_mangle)]
pub extern "C" fn vm_status_name(status: vm_status) -> *const c_char {
    let s: &'static str = match status {
        VM_OK => "VM_OK\0",
        VM_ERR_NULL => "VM_ERR_NULL\0",
        VM_ERR_INVALID_ARGUMENT => "VM_ERR_INVALID_ARGUMENT\0",
        VM_ERR_INVALID_MESH => "VM_ERR_INVALID_MESH\0",
        VM_ERR_KEY_COLLISION => "VM_ERR_KEY_COLLISION\0",
        VM_ERR_INFEASIBLE => "VM_ERR_INFEASIBLE\0",
        VM_ERR_CANCELLED => "VM_ERR_CANCELLED\0",
        VM_ERR_BUFFER_TOO_SMALL => "VM_ERR_BUFFER_TOO_SMALL\0",
        VM_ERR_UNSUPPORTED => "VM_ERR_UNSUPPORTED\0",
        VM_ERR_LIMIT => "VM_ERR_LIMIT\0",
        VM_ERR_INTERNAL => "VM_ERR_INTERNAL\0",
        VM_ERR_NEAR_MEDIAL_AXIS => "VM_ERR_NEAR_MEDIAL_AXIS\0",
        _ => "VM_ERR_UNKNOWN\0",
    };
    s.as_ptr().cast()
}

// The literals below repeat constants of the Rust core (cbindgen cannot follow paths);
// tests/header.rs checks that they agree.

/// Largest number of output poses `vm_solve` accepts (`VM_ERR_LIMIT` above).
pub const VM_MAX_SAMPLE_COUNT: u32 = 4_000_000;
/// Quaternions whose norm differs from 1 by more than this are `VM_ERR_INVALID_ARGUMENT`.
pub const VM_QUATERNION_NORM_TOLERANCE: f64 = 1e-6;
/// Largest magnitude of a mesh vertex, sample point, weight or key translation component
/// (larger values are `VM_ERR_INVALID_MESH` / `VM_ERR_INVALID_ARGUMENT`).
pub const VM_MAX_COORDINATE: f64 = 1e15;
/// Shortest key interval relative to the motion's whole duration
/// (`VM_ERR_INVALID_ARGUMENT` below).
pub const VM_MIN_RELATIVE_INTERVAL: f64 = 1e-12;
/// Normalised uniqueness margin of the closest rotation below which an affine map counts as
/// near the medial axis (`vm_body_project`, CMD's fallback).
pub const VM_MEDIAL_AXIS_MARGIN: f64 = 0.05;
/// `vm_solve` in a scene checks the motion at every output pose and at this many minus one
/// evenly spaced points of `vm_motion_sample` between consecutive output poses.
pub const VM_CLEARANCE_SUBSTEPS: u32 = 10;
