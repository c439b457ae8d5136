//! The C ABI of the evaluator (feature `capi`): load a model from a file or
//! bytes, ask its names and box, query into caller-provided arrays, free it.
//! The header `include/hoogoven_rom.h` is generated from this file by
//! cbindgen (`tests/capi.rs` checks it is up to date; `HOOGOVEN_UPDATE_HEADER=1`
//! rewrites it).
//!
//! Owns: the only `unsafe` code of the crate: turning C pointers into Rust
//! references after checking them for null, and the lengths the caller
//! gives. Must not: panic across the boundary (every entry point catches
//! unwinding and returns an error code), or keep pointers the caller owns.
//!
//! Return codes of `int` functions: [`HG_OK`] (0), [`HG_OUT_OF_BOX`] (1, an
//! answer at the nearest point of the box, flagged), negative on error.
#![allow(unsafe_code)]

use std::boxed::Box;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::string::{String, ToString};

use crate::model::{Answer, Model, QueryError};

/// Success.
pub const HG_OK: i32 = 0;
/// Success, but the query was outside the training box (values are those
/// at the nearest point of the box; see `out_of_box`).
pub const HG_OUT_OF_BOX: i32 = 1;
/// A required pointer (model, array or string buffer) was NULL.
pub const HG_ERR_NULL: i32 = -1;
/// The number of parameters given differs from the model's.
pub const HG_ERR_PARAM_COUNT: i32 = -2;
/// A parameter value is NaN or infinite.
pub const HG_ERR_NOT_FINITE: i32 = -3;
/// An output array or string buffer is too small.
pub const HG_ERR_BUFFER: i32 = -4;
/// An index is out of range.
pub const HG_ERR_INDEX: i32 = -5;
/// An internal error (a caught panic; please report it).
pub const HG_ERR_INTERNAL: i32 = -6;

/// A loaded model (opaque to C).
pub struct HgModel {
    model: Model,
}

/// Copies `msg` into the caller's buffer `buf` of `len` bytes, NUL-terminated
/// and truncated to fit: [`HG_OK`], [`HG_ERR_NULL`] for a NULL `buf`,
/// [`HG_ERR_BUFFER`] when `len` is 0 or `msg` was truncated.
fn write_c_string(msg: &str, buf: *mut c_char, len: usize) -> i32 {
    if buf.is_null() {
        return HG_ERR_NULL;
    }
    if len == 0 {
        return HG_ERR_BUFFER;
    }
    let bytes = msg.as_bytes();
    let n = bytes.len().min(len - 1);
    // SAFETY: the caller promises `buf` points to `len` writable bytes; we
    // write n + 1 <= len of them.
    unsafe {
        core::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
        *buf.add(n) = 0;
    }
    if n == bytes.len() {
        HG_OK
    } else {
        HG_ERR_BUFFER
    }
}

fn load(result: Result<Model, String>, err: *mut c_char, err_len: usize) -> *mut HgModel {
    match result {
        Ok(model) => Box::into_raw(Box::new(HgModel { model })),
        Err(e) => {
            write_c_string(&e, err, err_len);
            core::ptr::null_mut()
        }
    }
}

/// Loads a model file. Returns NULL on failure, with the reason (naming the
/// file and the byte offset) in `err` (`err_len` bytes, may be NULL).
/// On Unix the path is any bytes but NUL (as the system takes them, UTF-8
/// or not); elsewhere it must be UTF-8.
///
/// # Safety
/// `path` must be a NUL-terminated string; `err` NULL or `err_len` writable
/// bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_load_file(
    path: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> *mut HgModel {
    if path.is_null() {
        write_c_string("path is NULL", err, err_len);
        return core::ptr::null_mut();
    }
    // SAFETY: non-null and NUL-terminated per the contract.
    let path = unsafe { CStr::from_ptr(path) };
    let Some(path) = path_of(path) else {
        write_c_string(
            "path is not UTF-8 (on this system a path must be)",
            err,
            err_len,
        );
        return core::ptr::null_mut();
    };
    let r = catch_unwind(|| crate::json::read_model(path))
        .unwrap_or_else(|_| Err("internal error while loading".to_string()));
    load(r, err, err_len)
}

/// The path a C string names: its bytes as they are on Unix (a file name
/// need not be UTF-8 there; replacing bytes would name another file).
#[cfg(unix)]
fn path_of(c: &CStr) -> Option<&std::path::Path> {
    use std::os::unix::ffi::OsStrExt;
    Some(std::path::Path::new(std::ffi::OsStr::from_bytes(
        c.to_bytes(),
    )))
}

/// The path a C string names: UTF-8 only off Unix.
#[cfg(not(unix))]
fn path_of(c: &CStr) -> Option<&std::path::Path> {
    c.to_str().ok().map(std::path::Path::new)
}

/// Loads a model from the bytes of a model file. Returns NULL on failure,
/// with the reason in `err`.
///
/// # Safety
/// `bytes` must point to `len` readable bytes; `err` NULL or `err_len`
/// writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_load_bytes(
    bytes: *const u8,
    len: usize,
    err: *mut c_char,
    err_len: usize,
) -> *mut HgModel {
    if bytes.is_null() {
        write_c_string("bytes is NULL", err, err_len);
        return core::ptr::null_mut();
    }
    // SAFETY: the caller promises `len` readable bytes at `bytes`.
    let slice = unsafe { core::slice::from_raw_parts(bytes, len) };
    let r = catch_unwind(|| Model::from_bytes(slice).map_err(|e| e.to_string()))
        .unwrap_or_else(|_| Err("internal error while loading".to_string()));
    load(r, err, err_len)
}

/// Frees a model from `hg_model_load_*` (NULL is ignored).
///
/// # Safety
/// `model` must come from `hg_model_load_*` and not be freed before.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_free(model: *mut HgModel) {
    if !model.is_null() {
        // SAFETY: it came from Box::into_raw and is freed once.
        drop(unsafe { Box::from_raw(model) });
    }
}

fn model_ref<'a>(model: *const HgModel) -> Option<&'a Model> {
    // SAFETY: the caller promises a live model from `hg_model_load_*`.
    unsafe { model.as_ref() }.map(|m| &m.model)
}

/// Number of parameters (0 for NULL).
///
/// # Safety
/// `model` NULL or a live model.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_n_params(model: *const HgModel) -> usize {
    model_ref(model).map_or(0, |m| m.params.len())
}

/// Number of values of an answer, over all groups (0 for NULL).
///
/// # Safety
/// `model` NULL or a live model.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_n_values(model: *const HgModel) -> usize {
    model_ref(model).map_or(0, |m| m.n_values())
}

/// Name of parameter `i` into `buf` (`len` bytes, NUL-terminated):
/// `HG_OK`, `HG_ERR_NULL` (model or buf NULL), `HG_ERR_INDEX`, or
/// `HG_ERR_BUFFER` (truncated to fit).
///
/// # Safety
/// `model` NULL or a live model; `buf` `len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_param_name(
    model: *const HgModel,
    i: usize,
    buf: *mut c_char,
    len: usize,
) -> i32 {
    let Some(m) = model_ref(model) else {
        return HG_ERR_NULL;
    };
    let Some(p) = m.params.get(i) else {
        return HG_ERR_INDEX;
    };
    write_c_string(&p.name, buf, len)
}

/// Training box of parameter `i` [its units].
///
/// # Safety
/// `model` NULL or a live model; `min`, `max` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_param_box(
    model: *const HgModel,
    i: usize,
    min: *mut f64,
    max: *mut f64,
) -> i32 {
    let Some(m) = model_ref(model) else {
        return HG_ERR_NULL;
    };
    let Some(p) = m.params.get(i) else {
        return HG_ERR_INDEX;
    };
    if min.is_null() || max.is_null() {
        return HG_ERR_NULL;
    }
    // SAFETY: non-null writable per the contract.
    unsafe {
        *min = p.min;
        *max = p.max;
    }
    HG_OK
}

/// Name of value `i` of an answer into `buf`: `group/output` for a scalar,
/// `group/output[k]` for entry k of a profile. Codes as
/// `hg_model_param_name`.
///
/// # Safety
/// `model` NULL or a live model; `buf` `len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_value_name(
    model: *const HgModel,
    i: usize,
    buf: *mut c_char,
    len: usize,
) -> i32 {
    let Some(m) = model_ref(model) else {
        return HG_ERR_NULL;
    };
    let mut base = 0;
    for g in &m.groups {
        if i < base + g.n_values {
            let v = i - base;
            for o in &g.outputs {
                if v >= o.offset && v < o.offset + o.len {
                    let name = if o.profile {
                        std::format!("{}/{}[{}]", g.name, o.name, v - o.offset)
                    } else {
                        std::format!("{}/{}", g.name, o.name)
                    };
                    return write_c_string(&name, buf, len);
                }
            }
        }
        base += g.n_values;
    }
    HG_ERR_INDEX
}

/// Answers a query: `params` (`n_params` values, the model's order and
/// units) -> `values` and `errors` (held-out RMSE), each `n_values` long
/// (at least `hg_model_n_values`), and, unless NULL, `out_of_box`
/// (`n_params` long: distance outside the box per parameter in box widths,
/// finite: `DBL_MAX` for a query so far out that the distance overflows).
/// Returns `HG_OK`, `HG_OUT_OF_BOX` or a negative error code; a wrong
/// `n_params` is `HG_ERR_PARAM_COUNT` before `params` is touched.
///
/// # Safety
/// `model` a live model; the arrays as long as stated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hg_model_query(
    model: *const HgModel,
    params: *const f64,
    n_params: usize,
    values: *mut f64,
    errors: *mut f64,
    n_values: usize,
    out_of_box: *mut f64,
) -> i32 {
    let Some(m) = model_ref(model) else {
        return HG_ERR_NULL;
    };
    if params.is_null() || values.is_null() || errors.is_null() {
        return HG_ERR_NULL;
    }
    // NOTE: the count is checked before a slice is made of `params`: a
    // slice longer than the caller's array (or than isize::MAX bytes) is
    // undefined behaviour even unread.
    if n_params != m.params.len() {
        return HG_ERR_PARAM_COUNT;
    }
    if n_values < m.n_values() {
        return HG_ERR_BUFFER;
    }
    // SAFETY: non-null, and `n_params` values per the contract (the count
    // the model takes, checked above).
    let params = unsafe { core::slice::from_raw_parts(params, n_params) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut a = Box::new(Answer::EMPTY);
        m.query_into(params, &mut a).map(|()| a)
    }));
    let answer = match result {
        Ok(Ok(a)) => a,
        Ok(Err(QueryError::WrongCount { .. })) => return HG_ERR_PARAM_COUNT,
        Ok(Err(QueryError::NotFinite { .. })) => return HG_ERR_NOT_FINITE,
        Err(_) => return HG_ERR_INTERNAL,
    };
    let n = answer.n_values;
    // SAFETY: the caller gives n_values >= n writable entries in each array.
    unsafe {
        core::ptr::copy_nonoverlapping(answer.values.as_ptr(), values, n);
        core::ptr::copy_nonoverlapping(answer.errors.as_ptr(), errors, n);
        if !out_of_box.is_null() {
            core::ptr::copy_nonoverlapping(answer.out_of_box.as_ptr(), out_of_box, answer.n_params);
        }
    }
    if answer.inside() {
        HG_OK
    } else {
        HG_OUT_OF_BOX
    }
}
