//! # tessera_cells
//!
//! A cell is the set of particles that share a cell id. Its [`Anatomy`] says
//! which kinds form its membranes and which fill the compartments they bound
//! (the paper's M around C, NM around N); [`measure`] turns one state into a
//! [`CellMeasure`] per cell: particle counts by kind, centroid, area (2D) or
//! volume (3D), aspect ratio, height, contact with a basement membrane, and
//! seepage (compartment particles found outside their membrane).
//! [`plate_force_eq13`] scales a 2D section's plate contacts to the paper's
//! axisymmetric cell (eq 13); [`layer_shape`] reads an epithelial layer's
//! buckles, apical heights and detached cells.
//!
//! ```
//! use tessera_cells::{Anatomy, Basement, ParticleView, measure};
//! use tessera_core::{KindId, Vector};
//! // a square "membrane" of four M particles around one C
//! let (m, c) = (KindId(0), KindId(1));
//! let anatomy = Anatomy { membrane: Some(m), interior: vec![c], nuclear_membrane: None, nucleus: vec![] };
//! let mut x: Vec<Vector<2>> = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]].map(Vector::<2>::from).to_vec();
//! x.push(Vector::<2>::zeros());
//! let view = ParticleView { position: &x, radius: &[0.1; 5], kind: &[m, m, m, m, c], cell: &[Some(7); 5] };
//! let cells = measure(&view, &anatomy, &Basement::default(), 2);
//! assert_eq!(cells[0].cell, 7);
//! assert!((cells[0].size - 2.0).abs() < 1e-12); // the square's area
//! assert_eq!(cells[0].seepage, 0);
//! ```

mod layer;
mod measure;
mod plate_force;

pub use layer::{BUCKLE_THRESHOLD, LayerShape, layer_shape};
pub use measure::{Anatomy, Basement, CellMeasure, ParticleView, measure, measure_paper};
pub use plate_force::{PlateContact, plate_force_eq13, plate_force_geometric};
