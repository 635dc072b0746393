//! # tessera_io
//!
//! What a run leaves for people and tools to read: ParaView frames ([`vtp`],
//! [`pvd`]), CSV tables ([`Table`]), PNG pictures ([`render_png`]), SVG plots
//! ([`svg_plot`]), contact sheets of many runs' pictures ([`contact_sheet`]),
//! all written atomically ([`write_atomic`]) so that an
//! interrupted run leaves only complete files.

mod atomic;
mod contact_sheet;
mod picture;
mod plot;
mod table;
mod text;
mod vtp;

pub use atomic::write_atomic;
pub use contact_sheet::{SheetTile, contact_sheet};
pub use picture::{
    Disc, Legend, PictureInput, WallMark, category_colour, length_label, render_png, scale_bar_length,
    sequential_colour,
};
pub use plot::{Series, svg_plot};
pub use table::Table;
pub use vtp::{Frame, PvdEntry, WallFrame, WallShape, pvd, read_vtp, read_walls_vtp, vtp, wall_outline, walls_vtp};
