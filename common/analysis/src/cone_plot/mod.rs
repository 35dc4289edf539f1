//! `sg plot SCENE.json [--mode MODE] --svg OUT.svg`: the wrench-space cones of a scene drawn like
//! the paper's Figs. 2–3 (`ALGORITHMS.md` §4, §5, §8).
//!
//! The cones live in the scaled wrench space `(f_x, f_y, τ/L)`. A cone is a set of rays, so the
//! picture is a **gnomonic chart**: the ray `r` is drawn at `(r·e₁, r·e₂) / (r·a)` on the plane
//! tangent to the unit sphere at the axis `a` (the mean ray of the all-fixed cone). Great circles
//! map to lines, so every pointed cone of the front hemisphere becomes a convex polygon, a
//! two-ray cone a segment and a one-ray cone a dot; a plane through the origin (the
//! force-controlled subspace for `n_af = 2`) becomes a line.
//!
//! The command is three layers, one module each, each using only the ones before it:
//! - [`gnomonic`]: the chart geometry, pure ([`gnomonic::Chart`], [`gnomonic::ViewBox`],
//!   [`gnomonic::section`], [`gnomonic::cone_section`], [`gnomonic::plane_trace`]);
//! - [`picture`]: what is drawn for one scene ([`picture::ConePicture`]: which cones, which
//!   mode is highlighted, the control, colours, labels and legend), as plain data;
//! - [`svg`]: its layout and rendering with `plotters` ([`picture::ConePicture::to_svg`]).
//!
//! This file holds the command itself: the flags ([`Args`]), the request, the errors and [`run`].

pub mod gnomonic;
pub mod picture;
pub mod svg;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::mode_arg::{ModeArgError, parse_mode};
use crate::scene_file::{SceneFileError, load_scene};
use picture::{ConePicture, PictureError};

/// The flags of `sg plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Highlight and stamp this mode (Procedure WrenchStamping) instead of Algorithm 1.
    #[arg(long)]
    pub mode: Option<String>,
    /// The SVG file to write.
    #[arg(long, value_name = "FILE")]
    pub svg: PathBuf,
}

impl Args {
    /// The request these flags make.
    pub fn request(&self) -> PlotRequest {
        PlotRequest {
            mode: self.mode.clone(),
            svg: self.svg.clone(),
        }
    }
}

/// What `sg plot` was asked to do, apart from the scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotRequest {
    /// Highlight and stamp this mode instead of running Algorithm 1.
    pub mode: Option<String>,
    /// Where to write the SVG.
    pub svg: PathBuf,
}

/// Why `sg plot` wrote no picture.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The scene file could not be used.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// `--mode` does not fit the scene.
    #[error(transparent)]
    Mode(#[from] ModeArgError),
    /// The picture could not be made.
    #[error("{}: {source}", path.display())]
    Picture {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: PictureError,
    },
    /// The SVG could not be drawn.
    #[error("{}: {message}", path.display())]
    Draw {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The SVG could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The SVG file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// `sg plot PATH …`: loads the scene, draws its cones and writes the SVG; returns a one-line
/// summary for stdout.
///
/// # Errors
/// [`PlotError`] naming the file and the problem.
pub fn run(path: &Path, request: &PlotRequest) -> Result<String, PlotError> {
    let scene = load_scene(path)?;
    let mode = match &request.mode {
        None => None,
        Some(text) => Some(parse_mode(path, &scene, text)?),
    };
    let picture = ConePicture::new(&scene, mode.as_ref()).map_err(|source| PlotError::Picture {
        path: path.to_owned(),
        source,
    })?;
    let svg = picture.to_svg().map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })?;
    std::fs::write(&request.svg, svg).map_err(|source| PlotError::Write {
        path: request.svg.clone(),
        source,
    })?;
    Ok(format!(
        "wrote {}: {} candidate cones; {}",
        request.svg.display(),
        picture.modes.len(),
        picture.status
    ))
}
