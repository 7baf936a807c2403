//! Figure making: a small, data-oriented figure description and a renderer that writes
//! every figure as both PNG and SVG.
//!
//! * [`Figure`] / [`Series`] describe *what* to draw (plain data plus builder helpers).
//! * [`Cell`]s make a heat map (coloured by value, with a colour bar).
//! * [`save`] writes `<stem>.png` and `<stem>.svg`; [`save_grid`] writes small multiples
//!   (e.g. twelve joint trajectories) on one canvas.
//!
//! Output is deterministic (fixed palette, embedded DejaVu Sans font, no system fonts), and
//! rendering is robust to odd data: non-finite points are skipped, non-positive values are
//! skipped on log axes, constant or single-point series get a sensible range, and only a
//! figure with no drawable data at all is an error ([`PlotError::EmptyData`]).

mod axis;
mod clip;
mod coord;
mod error;
mod figure;
mod font;
mod heat;
mod render;
mod save;
mod style;
mod ticks;

pub use error::PlotError;
pub use figure::{Cell, Figure, LineStyle, Series};
pub use save::{grid_size, save, save_grid, PNG_SIZE};
pub use style::PALETTE;
