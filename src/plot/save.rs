//! Writing figures to disk: `<stem>.png` and `<stem>.svg`, each rendered to a hidden
//! temporary file in the same directory and then renamed into place, so readers never see
//! a half-written figure.

use std::ffi::OsString;
use std::fs;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axis::axes;
use super::error::PlotError;
use super::figure::Figure;
use super::font::ensure_font;
use super::render::{draw_figure, draw_placeholder, title_band};
use super::style::Layout;

/// Canvas size (width, height) in pixels of a single figure.
pub const PNG_SIZE: (u32, u32) = (1000, 650);

/// Minimum cell size of a grid, in pixels.
const CELL_MIN: (u32, u32) = (330, 260);
/// Font size of a grid's overall title (its band is twice as high).
const GRID_TITLE_PX: u32 = 26;
/// Refuse canvases larger than this many pixels (memory guard).
const MAX_PIXELS: u64 = 60_000_000;

/// Writes `fig` as `<stem>.png` ([`PNG_SIZE`]) and `<stem>.svg`; returns both paths (PNG first).
///
/// `stem` is the path without extension; missing parent directories are created. Errors:
/// [`PlotError::EmptyData`] if no series or polygon has a drawable point (nothing is written
/// then), [`PlotError::Io`], or [`PlotError::Render`].
pub fn save(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    axes(fig)?;
    write_both(&Scene::Single(fig), PNG_SIZE, stem)
}

/// Writes small multiples: `figs` in row-major order on a grid with `cols` columns (clamped
/// to `1..=figs.len()`) under an overall `title`, as `<stem>.png` (size [`grid_size`]) and
/// `<stem>.svg`. Figures without drawable data show "(no data)"; it is an error
/// ([`PlotError::EmptyData`]) only if all of them (or `figs` itself) are empty.
pub fn save_grid(
    figs: &[Figure],
    cols: usize,
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    if figs.iter().all(|f| axes(f).is_err()) {
        return Err(PlotError::EmptyData(format!(
            "grid {title:?}: all {} figures are empty",
            figs.len()
        )));
    }
    let (cols, rows) = grid_shape(figs.len(), cols);
    let scene = Scene::Grid {
        figs,
        cols,
        rows,
        title,
    };
    write_both(&scene, grid_size(figs.len(), cols), stem)
}

/// Canvas size (width, height) in pixels of a grid of `n` figures in `cols` columns: the
/// width stays near [`PNG_SIZE`] unless cells would get too narrow, the height grows with the
/// number of rows.
pub fn grid_size(n: usize, cols: usize) -> (u32, u32) {
    let (cols, rows) = grid_shape(n, cols);
    let cell_w = (PNG_SIZE.0 / cols as u32).max(CELL_MIN.0);
    let cell_h = (cell_w * 65 / 100).max(CELL_MIN.1);
    (
        cell_w * cols as u32,
        2 * GRID_TITLE_PX + cell_h * rows as u32,
    )
}

/// (columns, rows), both at least 1.
fn grid_shape(n: usize, cols: usize) -> (usize, usize) {
    let n = n.max(1);
    let cols = cols.clamp(1, n).min(64);
    (cols, n.div_ceil(cols))
}

/// What to draw on a canvas.
enum Scene<'a> {
    Single(&'a Figure),
    Grid {
        figs: &'a [Figure],
        cols: usize,
        rows: usize,
        title: &'a str,
    },
}

impl Scene<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(PlotError::render)?;
        match self {
            Scene::Single(fig) => draw_figure(root, fig, &Layout::SINGLE),
            Scene::Grid {
                figs,
                cols,
                rows,
                title,
            } => {
                let body = title_band(root, title, GRID_TITLE_PX)?;
                for (cell, fig) in body.split_evenly((*rows, *cols)).iter().zip(figs.iter()) {
                    match draw_figure(cell, fig, &Layout::CELL) {
                        Err(PlotError::EmptyData(_)) => draw_placeholder(cell, fig, &Layout::CELL)?,
                        other => other?,
                    }
                }
                Ok(())
            }
        }
    }
}

/// Renders `scene` to both formats (temporary files first), then renames them into place.
fn write_both(scene: &Scene, size: (u32, u32), stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if u64::from(size.0) * u64::from(size.1) > MAX_PIXELS {
        return Err(PlotError::Render(format!(
            "canvas {}×{} is too large",
            size.0, size.1
        )));
    }
    ensure_font()?;
    let name = stem.file_name().ok_or_else(|| PlotError::Io {
        path: stem.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "figure stem has no file name",
        ),
    })?;
    let dir = stem.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let finals = [with_ext(stem, "png"), with_ext(stem, "svg")];
    let tmps = ["png", "svg"].map(|ext| {
        let mut n = OsString::from(".");
        n.push(name);
        n.push(".tmp.");
        n.push(ext);
        dir.map_or_else(|| PathBuf::from(&n), |d| d.join(&n))
    });

    let svg = guarded(|| {
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
            scene.draw(&root)?;
            root.present().map_err(PlotError::render)?;
        }
        Ok(buf)
    })?;
    let result = (|| {
        // The bitmap backend picks its encoder from the extension, hence `.tmp.png`.
        guarded(|| {
            let root = BitMapBackend::new(&tmps[0], size).into_drawing_area();
            scene.draw(&root)?;
            root.present().map_err(PlotError::render)
        })?;
        fs::write(&tmps[1], svg).map_err(io_err(&tmps[1]))?;
        for (tmp, fin) in tmps.iter().zip(&finals) {
            fs::rename(tmp, fin).map_err(io_err(fin))?;
        }
        Ok(finals.to_vec())
    })();
    if result.is_err() {
        for tmp in &tmps {
            let _ = fs::remove_file(tmp);
        }
    }
    result
}

/// Runs a rendering step, turning a panic inside the drawing library into an error.
fn guarded<T>(f: impl FnOnce() -> Result<T, PlotError>) -> Result<T, PlotError> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|panic| {
        let msg = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(PlotError::Render(format!(
            "the drawing library panicked: {msg}"
        )))
    })
}

fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PlotError + '_ {
    move |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    }
}
