//! PNG pictures of a run, like the figures of the reference study: slices
//! of the particle bed coloured by layer tag, material, residence time,
//! force or velocity (`render_particles_png`, `render_spheres_png`), and
//! grid fields such as gas speed with velocity arrows or solid fraction
//! (`render_field_png`); each with a legend or colour bar, a scale bar,
//! axes in metres, a title and text lines, and overlay lines (walls,
//! shrink lines of a cohesive zone). Saved frames are read back with
//! `read_spheres_vtp` so pictures can be redrawn from an output folder.
//!
//! Owns: the pictures and their layout (`figure`), a small anti-aliased
//! raster canvas with the embedded DejaVu Sans font (`canvas`), colours
//! (`colour`), views (`view`), the sphere and field renderers (`slice`,
//! `field`), wall outlines (`walls`) and the frame reader (`frames`).
//! Must not: change simulation state, choose output intervals or file
//! names of a run, or panic on anything a caller passes: bad views and
//! mismatched columns are errors that name the field.
//!
//! Every file is written atomically (`io::write_atomic`).
//!
//! ```no_run
//! use hoogoven_fullsim::render::{Colouring, Overlay, SliceView, render_particles_png};
//! # fn demo(particles: &hoogoven_fullsim::particles::ParticleSet) -> Result<(), hoogoven_fullsim::render::RenderError> {
//! let colouring = Colouring::categorical(&particles.tag, "layer tag");
//! let overlay = Overlay { title: "demo-slot".into(), lines: vec!["t = 0.50 s".into()], ..Overlay::default() };
//! render_particles_png("layers.png".as_ref(), particles, &SliceView::default(), &colouring, &overlay)?;
//! # Ok(()) }
//! ```

mod canvas;
pub mod colour;
mod field;
mod figure;
mod frames;
mod slice;
mod view;
mod walls;

pub use canvas::{Canvas, HAlign, Image, VAlign};
pub use colour::{ColourMap, Rgb, ScalarRange};
pub use field::{Arrows, FieldView, render_field};
pub use figure::{ColourBar, LegendEntry, Picture, ScaleBar};
pub use frames::{Column, ColumnData, FrameData, list_frames, read_pvd, read_spheres_vtp};
pub use slice::{Categorical, Colouring, Scalar, render_spheres, slice_bounds};
pub use view::{Axis, Bounds, MAX_HEIGHT, Overlay, PixelMap, Polyline, SliceView, WIDTH_RANGE};
pub use walls::wall_polylines;

use crate::Vec3;
use crate::io::{AtomicWriteError, write_atomic};
use crate::particles::ParticleSet;
use std::path::{Path, PathBuf};

/// Why a picture could not be made or a frame not read.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("picture: {field} = {value} is not usable: expected {expected}")]
    BadView {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("picture: {what} has {len} values, expected {expected} (one per sphere or cell)")]
    Length {
        what: String,
        len: usize,
        expected: usize,
    },
    #[error("picture: the embedded font (assets/DejaVuSans.ttf) does not parse")]
    Font,
    #[error("{path}: cannot encode the PNG: {source}")]
    Encode {
        path: PathBuf,
        source: png::EncodingError,
    },
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {what}")]
    Parse { path: PathBuf, what: String },
}

impl RenderError {
    pub(crate) fn bad_view(
        field: &'static str,
        value: impl std::fmt::Display,
        expected: &'static str,
    ) -> Self {
        RenderError::BadView {
            field,
            value: value.to_string(),
            expected,
        }
    }
}

/// Renders the owned spheres of `particles` to a PNG at `path`
/// (atomically). The colouring holds one value per owned sphere, or per
/// sphere including ghosts (the ghosts' values are ignored).
pub fn render_particles_png(
    path: &Path,
    particles: &ParticleSet,
    view: &SliceView,
    colouring: &Colouring,
    overlay: &Overlay,
) -> Result<(), RenderError> {
    let n = particles.owned();
    let colouring = match colouring {
        Colouring::Categorical(c) if c.values.len() == particles.len() => colouring.truncated(n),
        Colouring::Scalar(s) if s.values.len() == particles.len() => colouring.truncated(n),
        _ => colouring.clone(),
    };
    let picture = render_spheres(
        &particles.pos[..n],
        &particles.radius[..n],
        view,
        &colouring,
        overlay,
    )?;
    write_png(path, &picture.image)
}

/// Renders spheres given as plain slices (centres [m], radii [m], and the
/// colouring's values, one per sphere) to a PNG at `path` (atomically):
/// for frames read back with [`read_spheres_vtp`].
pub fn render_spheres_png(
    path: &Path,
    pos: &[Vec3],
    radius: &[f64],
    view: &SliceView,
    colouring: &Colouring,
    overlay: &Overlay,
) -> Result<(), RenderError> {
    let picture = render_spheres(pos, radius, view, colouring, overlay)?;
    write_png(path, &picture.image)
}

/// Renders a grid field to a PNG at `path` (atomically).
pub fn render_field_png(path: &Path, field: &FieldView) -> Result<(), RenderError> {
    let picture = render_field(field)?;
    write_png(path, &picture.image)
}

/// Encodes `image` as PNG and writes it to `path` atomically.
pub fn write_png(path: &Path, image: &Image) -> Result<(), RenderError> {
    let bytes = image.encode_png().map_err(|source| RenderError::Encode {
        path: path.into(),
        source,
    })?;
    write_atomic(path, &bytes)?;
    Ok(())
}
